"""The learned-adversary recipe (*ours*): PPO of PA-AD's director against a fixed trained policy.

``torchrl-suas adversary victim=<checkpoint, run folder or shipped name> key=value ...``

The strongest attacks of the evaluation suite take one local gradient step (or ten) against a value
or a KL. A learned adversary instead learns, from whole episodes, which wrong action to induce and
when (ATLA, PA-AD). It runs the phase-1 loop (:func:`torchrl_suas.training.loop.train`) with the env
swapped:

- env: :class:`~torchrl_suas.envs.AirspaceEnv` + :class:`~torchrl_suas.transforms.VictimTransform`: the
  frozen victim flies the aircraft on observations R-contaminated (``corruption_prob``, default 1)
  by a targeted attack towards the director's action, in the evaluation's box;
- reward: minus the separation part of ``eq:reward`` on the true state (losses of separation, NMACs);
- model, loss, GAE, replay buffer: phase 1's (a fresh Fig. 2 actor-critic, ``ClipPPOLoss``).

Evaluate a victim against its director with the suite entry ``pa_ad@adversary``:
``torchrl-suas evaluate policies=[<victim>] adversaries=[<this run's folder>] attacks=[pa_ad@adversary]``.
The composition is :func:`torchrl_suas.training.phases.train_adversary`; the schema is
:class:`~torchrl_suas.training.config.AdversaryConfig`.
"""

from __future__ import annotations

from torchrl_suas.training.config import AdversaryConfig
from torchrl_suas.training.phases import train_adversary

__all__ = ["AdversaryConfig", "run"]


def run(cfg: AdversaryConfig) -> dict:
    """The ``adversary`` recipe; returns :func:`~torchrl_suas.training.loop.train`'s summary."""
    return train_adversary(cfg)
