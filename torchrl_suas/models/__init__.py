"""Shared attention actor-critic of the paper's Fig. 2 (Section III-B), as TorchRL modules.

- :mod:`~torchrl_suas.models.normalization`: fixed physical-unit input scales;
- :mod:`~torchrl_suas.models.attention`: the shared encoder (FC + LeakyReLU, masked attention);
- :mod:`~torchrl_suas.models.config`: :class:`SUASActorCriticConfig`;
- :mod:`~torchrl_suas.models.actor_critic`: :func:`make_actor_critic` (``ActorValueOperator``);
- :mod:`~torchrl_suas.models.averaging`: the weight average (SWA) of a run's last checkpoints.
"""

from torchrl_suas.models.actor_critic import (
    ACTION_KEY,
    EMBEDDING_KEY,
    INTRUDER_MASK_KEY,
    LOG_PROB_KEY,
    LOGITS_KEY,
    OBSERVATION_KEY,
    VALUE_KEY,
    SUASActorCritic,
    make_actor_critic,
    make_head,
)
from torchrl_suas.models.attention import MaskedAttentionPooling, SUASEncoder, fc_leaky_relu
from torchrl_suas.models.config import SUASActorCriticConfig
from torchrl_suas.models.normalization import (
    N_NORMALIZED_FEATURES,
    N_RAW_FEATURES,
    ObservationScales,
    normalize_rows,
)

__all__ = [
    "ACTION_KEY",
    "EMBEDDING_KEY",
    "INTRUDER_MASK_KEY",
    "LOG_PROB_KEY",
    "LOGITS_KEY",
    "OBSERVATION_KEY",
    "VALUE_KEY",
    "N_NORMALIZED_FEATURES",
    "N_RAW_FEATURES",
    "MaskedAttentionPooling",
    "ObservationScales",
    "SUASActorCritic",
    "SUASActorCriticConfig",
    "SUASEncoder",
    "fc_leaky_relu",
    "make_actor_critic",
    "make_head",
    "normalize_rows",
]
