"""Phase-1 recipe: nominal PPO of the shared attention actor-critic (paper Section III-B, IV-A).

``torchrl-suas train key=value ...`` (or :func:`run`) trains the Fig. 2 actor-critic on clean
observations (``R = 0``), composed of TorchRL parts (:mod:`torchrl_suas.training.builders`):

- env: the batched :class:`~torchrl_suas.envs.AirspaceEnv` (``num_envs`` airspaces);
- collector: a :class:`~torchrl.collectors.Collector` (``collector_workers > 1``: a multi-process
  ``MultiSyncCollector``, one batched env per worker; ``collector.backend=ray
  collector.num_collectors=N``: TorchRL's Ray collector, :mod:`torchrl_suas.training.ray_collector`);
- model: :func:`~torchrl_suas.models.make_actor_critic` (``model.*``);
- advantage: :class:`~torchrl.objectives.value.GAE` (lambda 0.95, gamma 0.99) on active aircraft
  (:mod:`torchrl_suas.training.advantage`), with the critic predicting standardised returns
  (``PopArtValueNorm``, ``value_norm``);
- replay buffer: a ``TensorDictReplayBuffer`` over the active agent rows with
  ``SamplerWithoutReplacement``, ``epochs`` passes of ``minibatch_size`` rows;
- loss: :class:`~torchrl.objectives.ClipPPOLoss` (epsilon 0.2, c_V 0.5, c_H 0.1, the squared error of
  ``eq:robust_value_loss``), Adam (lr 2.5e-4), gradient-norm clipping.

The composition is :func:`torchrl_suas.training.phases.train_nominal`; the loop, checkpoints, exact
resume and logging are :func:`torchrl_suas.training.loop.train`; the schema and its defaults are
:class:`~torchrl_suas.training.config.TrainConfig`.
"""

from __future__ import annotations

from torchrl_suas.training.config import TrainConfig
from torchrl_suas.training.phases import train_nominal

__all__ = ["TrainConfig", "run"]


def run(cfg: TrainConfig) -> dict:
    """The ``train`` recipe: nominal PPO (phase 1); returns a summary.

    Summary keys: ``run_dir``, ``checkpoint`` (the final one, ``<run_dir>/checkpoints/final.pt``),
    the :class:`~torchrl_suas.training.loop.TrainState` counters, ``agent_transitions_per_s`` and
    ``last_metrics``.
    """
    return train_nominal(cfg)
