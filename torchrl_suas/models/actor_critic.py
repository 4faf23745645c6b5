"""TorchRL builders for the shared attention actor-critic (paper Fig. 2, Section III-B).

"The actor and critic share a common observation encoder and differ only in their output heads"
(Section III-B). :func:`make_actor_critic` wires the :class:`~torchrl_suas.models.SUASEncoder`
(common operator), a policy head (3 logits, Categorical) and a value head into a TorchRL
:class:`~torchrl.modules.ActorValueOperator`; the returned policy and critic contain the *same*
encoder module, so ``ClipPPOLoss(actor_network=policy, critic_network=critic)`` trains one shared
encoder. With ``shared_encoder=False`` (not the paper's design) the value head reads the
observation through an encoder of its own.

Keys (multi-agent group ``"agents"``, as in the TorchRL sota ``mappo_ippo`` recipe):

- in: ``("agents", "observation")`` ``[*B, N, 1+m, 6]``, ``("agents", "intruder_mask")`` ``[*B, N, 1+m]``;
- common: ``("agents", "embedding")`` ``[*B, N, 2*hidden]``;
- actor: ``("agents", "logits")`` ``[*B, N, 3]``, ``("agents", "action")`` ``[*B, N]`` and, with
  ``return_log_prob``, ``("agents", "action_log_prob")`` ``[*B, N]`` (the name ``ClipPPOLoss`` reads
  from ``policy.log_prob_keys`` in TorchRL 0.14);
- critic: ``("agents", "state_value")`` ``[*B, N, 1]``: call ``loss.set_keys(value=VALUE_KEY, ...)``
  *before* ``loss.make_value_estimator(...)`` (ClipPPOLoss defaults to the root ``"state_value"``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Iterator

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torch.distributions import Categorical as CategoricalDist
from torchrl.data import Categorical, Composite, OneHot, TensorSpec
from torchrl.envs import EnvBase
from torchrl.modules import ActorValueOperator, OneHotCategorical, ProbabilisticActor, ValueOperator

from torchrl_suas.envs.keys import (
    ACTION_KEY,
    EMBEDDING_KEY,
    INTRUDER_MASK_KEY,
    LOG_PROB_KEY,
    LOGITS_KEY,
    OBSERVATION_KEY,
    VALUE_KEY,
)
from torchrl_suas.models.attention import SUASEncoder
from torchrl_suas.models.config import SUASActorCriticConfig
from torchrl_suas.models.normalization import N_RAW_FEATURES

__all__ = [
    "OBSERVATION_KEY",
    "INTRUDER_MASK_KEY",
    "EMBEDDING_KEY",
    "LOGITS_KEY",
    "ACTION_KEY",
    "LOG_PROB_KEY",
    "VALUE_KEY",
    "make_head",
    "EncodedHead",
    "SUASActorCritic",
    "make_actor_critic",
]



def make_head(in_features: int, hidden: int, out_features: int, layers: int, negative_slope: float) -> nn.Sequential:
    """Output head: ``layers`` x (Linear + LeakyReLU) then a linear output layer."""
    modules: list[nn.Module] = []
    width = in_features
    for _ in range(layers):
        modules += [nn.Linear(width, hidden), nn.LeakyReLU(negative_slope)]
        width = hidden
    modules.append(nn.Linear(width, out_features))
    return nn.Sequential(*modules)


class EncodedHead(nn.Module):
    """``head(encoder(observation, intruder_mask))``: a head with an encoder of its own."""

    def __init__(self, encoder: SUASEncoder, head: nn.Module) -> None:
        super().__init__()
        self.encoder = encoder
        self.head = head

    def forward(self, observation: torch.Tensor, intruder_mask: torch.Tensor) -> torch.Tensor:
        return self.head(self.encoder(observation, intruder_mask))


@dataclass
class SUASActorCritic:
    """What :func:`make_actor_critic` returns; unpacks as ``policy, critic, operator``.

    Attributes:
        policy: ``ProbabilisticActor``-style operator observation -> action (+ log-prob).
        critic: operator observation -> ``("agents", "state_value")``.
        operator: the :class:`~torchrl.modules.ActorValueOperator` holding both.
        encoder: the shared :class:`SUASEncoder` (same object inside ``policy`` and ``critic``).
        config, n_intruders, n_actions: the architecture, for :meth:`metadata`.
        policy_head, value_head: the two output heads (``value_head`` holds the critic's own encoder
            when ``config.shared_encoder`` is false).
    """

    policy: nn.Module
    critic: nn.Module
    operator: ActorValueOperator
    encoder: SUASEncoder
    config: SUASActorCriticConfig
    n_intruders: int
    n_actions: int
    policy_head: nn.Module | None = None
    value_head: nn.Module | None = None

    def parameter_groups(self) -> dict[str, list[nn.Parameter]]:
        """Parameters by part: ``encoder`` (the shared one), ``policy_head``, ``value_head``."""
        return {"encoder": list(self.encoder.parameters()), "policy_head": list(self.policy_head.parameters()),
                "value_head": list(self.value_head.parameters())}

    def __iter__(self) -> Iterator[nn.Module]:
        return iter((self.policy, self.critic, self.operator))

    def metadata(self) -> dict[str, Any]:
        """Plain dict describing the architecture (for checkpoints, see ``io.checkpoint``)."""
        return {"config": self.config.to_dict(), "n_intruders": self.n_intruders, "n_actions": self.n_actions}


def _resolve_specs(source: Any, action_spec: TensorSpec | None, observation_key, action_key):
    """Observation and action leaf specs from an env, a ``Composite`` or a leaf spec."""
    if isinstance(source, EnvBase):
        obs_spec = source.observation_spec[observation_key]
        if action_spec is None:
            action_spec = source.full_action_spec[action_key]
    elif isinstance(source, Composite):
        obs_spec = source[observation_key]
        if action_spec is None and action_key in source.keys(True, True):
            action_spec = source[action_key]
    elif isinstance(source, TensorSpec):
        obs_spec = source
    else:
        raise TypeError(f"expected an EnvBase or a TensorSpec, got {type(source).__name__}")
    if isinstance(action_spec, Composite):
        action_spec = action_spec[action_key]
    if action_spec is None:
        raise ValueError(f"no action spec: pass action_spec= or a spec/env holding {action_key!r}")
    return obs_spec, action_spec


def _n_intruders(obs_spec: TensorSpec) -> int:
    shape = tuple(obs_spec.shape)
    if len(shape) < 2 or shape[-1] != N_RAW_FEATURES or shape[-2] < 2:
        raise ValueError(
            f"observation spec shape must be [..., N, 1+m, {N_RAW_FEATURES}] with m >= 1, got {list(shape)}"
        )
    return shape[-2] - 1


def _n_actions(action_spec: TensorSpec) -> int:
    if not isinstance(action_spec, (Categorical, OneHot)):
        raise ValueError(f"action spec must be Categorical or OneHot, got {type(action_spec).__name__}")
    return int(action_spec.space.n)


def _configure(config: SUASActorCriticConfig | None, overrides: dict[str, Any]) -> SUASActorCriticConfig:
    config = config or SUASActorCriticConfig()
    names = {f.name for f in dataclasses.fields(config)}
    unknown = sorted(set(overrides) - names)
    if unknown:
        raise ValueError(f"unknown SUASActorCriticConfig field(s) {unknown}; known: {sorted(names)}")
    return dataclasses.replace(config, **overrides) if overrides else config


def make_actor_critic(
    source: EnvBase | TensorSpec,
    action_spec: TensorSpec | None = None,
    config: SUASActorCriticConfig | None = None,
    *,
    device: torch.device | str | None = None,
    observation_key=OBSERVATION_KEY,
    intruder_mask_key=INTRUDER_MASK_KEY,
    action_key=ACTION_KEY,
    return_log_prob: bool = True,
    **overrides: Any,
) -> SUASActorCritic:
    """Build the shared attention actor-critic of Fig. 2 as TorchRL modules.

    Args:
        source: an ``AirspaceEnv`` (or any env with the keys above), a ``Composite`` holding
            ``observation_key`` (and optionally ``action_key``), or the observation leaf spec.
            ``m`` is read from its shape ``[..., N, 1+m, 6]``.
        action_spec: ``Categorical(3)`` (index actions) or ``OneHot(3)``; read from ``source``
            when omitted.
        config: architecture; keyword ``overrides`` (e.g. ``hidden=128, heads=4``) replace fields.
        device: where to put the parameters (default: the env's device, else CPU).
        return_log_prob: whether the policy writes ``("agents", "action_log_prob")``.

    Returns:
        :class:`SUASActorCritic`; ``policy, critic, operator = make_actor_critic(...)`` works.
    """
    config = _configure(config, overrides)
    obs_spec, action_spec = _resolve_specs(source, action_spec, observation_key, action_key)
    n_intruders, n_actions = _n_intruders(obs_spec), _n_actions(action_spec)
    if device is None:
        device = getattr(source, "device", None) or "cpu"
    prefix = observation_key[:-1] if isinstance(observation_key, tuple) else ()
    embedding_key, logits_key = prefix + (EMBEDDING_KEY[-1],), prefix + (LOGITS_KEY[-1],)
    value_key = prefix + (VALUE_KEY[-1],)

    encoder = SUASEncoder(n_intruders, config)
    width = encoder.out_features
    policy_head = make_head(width, config.hidden, n_actions, config.head_layers, config.negative_slope)
    value_head = make_head(width, config.hidden, 1, config.head_layers, config.negative_slope)
    with torch.no_grad():
        policy_head[-1].weight.mul_(config.policy_init_scale)
        policy_head[-1].bias.zero_()

    common = TensorDictModule(encoder, in_keys=[observation_key, intruder_mask_key], out_keys=[embedding_key])
    actor = ProbabilisticActor(
        TensorDictModule(policy_head, in_keys=[embedding_key], out_keys=[logits_key]),
        in_keys={"logits": logits_key},
        out_keys=[action_key],
        spec=action_spec,
        distribution_class=OneHotCategorical if isinstance(action_spec, OneHot) else CategoricalDist,
        return_log_prob=return_log_prob,
    )
    if config.shared_encoder:
        value = ValueOperator(value_head, in_keys=[embedding_key], out_keys=[value_key])
    else:
        value_head = EncodedHead(SUASEncoder(n_intruders, config), value_head)
        value = ValueOperator(value_head, in_keys=[observation_key, intruder_mask_key], out_keys=[value_key])
    operator = ActorValueOperator(common, actor, value).to(device)
    return SUASActorCritic(
        policy=operator.get_policy_operator(),
        critic=operator.get_value_operator(),
        operator=operator,
        encoder=encoder,
        config=config,
        n_intruders=n_intruders,
        n_actions=n_actions,
        policy_head=policy_head,
        value_head=value_head,
    )
