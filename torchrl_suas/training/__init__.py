"""The training framework of both phases (the recipes ``train`` and ``robust`` compose it).

- :mod:`~torchrl_suas.training.config`: the schemas :class:`TrainConfig`, :class:`RobustConfig`,
  :class:`AdversaryConfig`;
- :mod:`~torchrl_suas.training.phases`: :func:`train_nominal`, :func:`train_robust`, :func:`train_adversary`;
- :mod:`~torchrl_suas.training.builders`: the TorchRL parts a run is made of (``make_*``);
- :mod:`~torchrl_suas.training.advantage`: masked multi-agent GAE and the active agent rows;
- :mod:`~torchrl_suas.training.loop`: :func:`train`, :func:`ppo_update`, :class:`TrainHook` (callbacks);
- :mod:`~torchrl_suas.training.resume`: checkpoints, resume in place or as a fork;
- :mod:`~torchrl_suas.training.curriculum`: phase 2's R curriculum (Algorithm 1, line 7);
- :mod:`~torchrl_suas.training.diagnostics`: per-iteration decisiveness and per-term gradient norms;
- :mod:`~torchrl_suas.training.schedules`: coefficient schedules over the training budget.
"""

from torchrl_suas.training.advantage import active_rows, compute_advantages, normalize_advantage, prepare_batch
from torchrl_suas.training.builders import (
    collector_policy,
    episode_seed,
    make_adversary_env,
    make_advantage,
    make_collector,
    make_env,
    make_loss,
    make_model,
    make_optimizer,
    make_robust_env,
    make_robust_loss,
    make_value_norm,
    start_episode,
)
from torchrl_suas.training.config import PAPER_CURRICULUM, AdversaryConfig, RobustConfig, TrainConfig
from torchrl_suas.training.curriculum import CurriculumHook, SpoofSeedHook, curriculum_value
from torchrl_suas.training.diagnostics import ACTION_NAMES, policy_statistics, term_gradient_norms
from torchrl_suas.training.loop import TrainContext, TrainHook, TrainState, batch_stats, ppo_update, train
from torchrl_suas.training.resume import RESUME_MUTABLE, save_training_checkpoint
from torchrl_suas.training.schedules import SCHEDULES, scheduled_value

__all__ = [
    "ACTION_NAMES",
    "PAPER_CURRICULUM",
    "RESUME_MUTABLE",
    "SCHEDULES",
    "AdversaryConfig",
    "CurriculumHook",
    "RobustConfig",
    "SpoofSeedHook",
    "TrainConfig",
    "TrainContext",
    "TrainHook",
    "TrainState",
    "active_rows",
    "batch_stats",
    "collector_policy",
    "compute_advantages",
    "curriculum_value",
    "episode_seed",
    "make_adversary_env",
    "make_advantage",
    "make_collector",
    "make_env",
    "make_loss",
    "make_model",
    "make_optimizer",
    "make_robust_env",
    "make_robust_loss",
    "make_value_norm",
    "normalize_advantage",
    "policy_statistics",
    "prepare_batch",
    "ppo_update",
    "save_training_checkpoint",
    "scheduled_value",
    "start_episode",
    "term_gradient_norms",
    "train",
]
