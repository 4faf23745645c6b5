"""The two training phases of Algorithm 1, each composed of the library's parts.

- :func:`train_nominal` (phase 1, the ``train`` recipe): PPO of the Fig. 2 actor-critic on clean
  observations, :func:`~torchrl_suas.training.loop.train` with the default env and ``ClipPPOLoss``;
- :func:`train_robust` (phase 2, the ``robust`` recipe): the same loop on
  ``AirspaceEnv`` + ``GPSSpoofTransform`` driven by the frozen teacher critic, with
  :class:`~torchrl_suas.losses.RobustClipPPOLoss` anchored on the frozen teacher actor and the R
  curriculum hook;
- :func:`train_adversary` (ours, the ``adversary`` recipe): the same loop on ``AirspaceEnv`` +
  :class:`~torchrl_suas.transforms.VictimTransform`, PPO of a learned adversary against a fixed
  trained policy (the ``pa_ad@adversary`` entry of the evaluation suite).

:data:`PHASES` maps a recipe name to its schema and entry point, for pipelines that run trainings
as stages (:mod:`torchrl_suas.experiments.pipeline`).
"""

from __future__ import annotations

import functools
from typing import Sequence

from torchrl_suas.training.adversary import LearnerAdversaryHook
from torchrl_suas.training.builders import (load_teacher, make_adversary_env, make_env, make_loss, make_robust_env,
                                            make_robust_loss)
from torchrl_suas.training.config import AdversaryConfig, RobustConfig, TrainConfig
from torchrl_suas.training.curriculum import CurriculumHook, SpoofSeedHook
from torchrl_suas.training.loop import TrainHook, train

__all__ = ["train_nominal", "train_robust", "train_adversary", "PHASES"]


def train_nominal(cfg: TrainConfig, hooks: Sequence[TrainHook] = ()) -> dict:
    """Phase 1: nominal PPO; returns :func:`~torchrl_suas.training.loop.train`'s summary. ``hooks``:
    extra :class:`~torchrl_suas.training.TrainHook` callbacks."""
    return train(cfg, recipe="train", env_factory=make_env, loss_factory=make_loss, hooks=list(hooks))


def train_robust(cfg: RobustConfig, hooks: Sequence[TrainHook] = ()) -> dict:
    """Phase 2 (Algorithm 1): robust PPO under R-contamination; returns
    :func:`~torchrl_suas.training.loop.train`'s summary. ``(theta, phi)`` start fresh, or from the
    teacher with ``warm_start``; ``attack_target=policy_critic`` / ``policy_actor`` (or a white-box
    ``attack_mix`` entry) attacks the critic / actor being trained
    (:mod:`~torchrl_suas.training.adversary`); ``hooks`` run after the curriculum (and adversary) hook."""
    teacher = load_teacher(cfg, make_env(cfg, 1))

    def init_model(ac):
        if cfg.warm_start:
            ac.operator.load_state_dict(teacher.operator.state_dict())

    specs = cfg.adversary()
    adversary = ([LearnerAdversaryHook(specs, teacher, compact=cfg.attack_mix_compact)]
                 if any(spec.white_box for spec in specs) else [])
    return train(cfg, recipe="robust", env_factory=make_robust_env,
                 loss_factory=functools.partial(make_robust_loss, teacher_policy=teacher.policy),
                 hooks=[CurriculumHook(), *adversary, *hooks], init_model=init_model)


def train_adversary(cfg: AdversaryConfig, hooks: Sequence[TrainHook] = ()) -> dict:
    """The learned adversary (PA-AD's director) of ``cfg.victim``: PPO of a fresh Fig. 2
    actor-critic whose actions are the target actions of
    :class:`~torchrl_suas.transforms.VictimTransform`, rewarded by the victim's losses of separation;
    returns :func:`~torchrl_suas.training.loop.train`'s summary. Its checkpoint is the director of the
    evaluation entry ``pa_ad@adversary`` (``evaluate adversaries=[...]``)."""
    return train(cfg, recipe="adversary", env_factory=make_adversary_env, loss_factory=make_loss,
                 hooks=[SpoofSeedHook(), *hooks])


#: recipe name -> (schema, entry point)
PHASES = {"train": (TrainConfig, train_nominal), "robust": (RobustConfig, train_robust),
          "adversary": (AdversaryConfig, train_adversary)}
