"""The box of ``eq:uncertainty_set``, the attack interface and the attack registry.

- box maths: :func:`project` onto ``Omega(S)``, :func:`first_order_xi` (Theorem 1),
  :func:`uniform_in_box`, and the random draws every attack takes from the transform's generator;
- :class:`AttackContext`: what an attack may read besides ``S`` and ``kappa``, and
  :func:`gather_agents`, the context of a subset of the agents;
- :class:`Attack`: the base class and its three hooks;
- :data:`ATTACKS`, :func:`register_attack`, :func:`make_attack`: the registry. The built-in attacks
  are added to it by :mod:`torchrl_suas.transforms.attacks` on import.

This module imports nothing from the other attack modules.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, ClassVar, Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.utils import NestedKey
from torch import nn

from torchrl_suas.transforms.keys import OBS_KEY, group_of

__all__ = [
    "project",
    "first_order_xi",
    "uniform_in_box",
    "AttackContext",
    "gather_agents",
    "Attack",
    "ATTACKS",
    "register_attack",
    "make_attack",
]


# --------------------------------------------------------------------------- box helpers
def project(xi: torch.Tensor, obs: torch.Tensor, kappa: torch.Tensor) -> torch.Tensor:
    """Projection onto ``Omega(S)`` (``eq:uncertainty_set``): ``S + clip(Xi - S, -kappa, kappa)``.

    Entries with ``kappa == 0`` are returned as ``S`` exactly (also if ``Xi`` is NaN there).
    """
    delta = torch.maximum(torch.minimum(xi - obs, kappa), -kappa)
    return torch.where(kappa > 0, obs + delta, obs)


def first_order_xi(obs: torch.Tensor, grad: torch.Tensor, kappa: torch.Tensor) -> torch.Tensor:
    """``eq:first_order_adversarial_state``: ``Xi = S - kappa * sign(grad_S V(S))`` (Theorem 1).

    The exact minimiser of the linearised problem ``eq:linearized_adversary_problem`` over the box;
    its value is Corollary 1's ``V(S) - ||kappa * grad V(S)||_1`` to first order.
    """
    return torch.where(kappa > 0, obs - kappa * torch.sign(grad), obs)


def _event_view(t: torch.Tensor, event_dims: int) -> torch.Tensor:
    """``[*agent_shape]`` -> ``[*agent_shape, 1, ..., 1]`` to broadcast over one agent's observation."""
    return t.reshape((*t.shape, *([1] * event_dims)))


def _rand(shape, like: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    return torch.rand(shape, generator=generator, device=like.device, dtype=like.dtype)


def _randn(shape, like: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    return torch.randn(shape, generator=generator, device=like.device, dtype=like.dtype)


def uniform_in_box(obs: torch.Tensor, kappa: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    """A uniform sample of ``Omega(S)``."""
    u = _rand(obs.shape, obs, generator)
    return project(obs + kappa * (2.0 * u - 1.0), obs, kappa)


# --------------------------------------------------------------------------- context
@dataclass
class AttackContext:
    """What an attack may read besides ``S`` and ``kappa``.

    Attributes:
        generator: the random generator (the transform's, on the observation's device).
        event_dims: trailing dims of the observation that form one agent's observation
            (2 for ``AirspaceEnv`` ``[1+m, 6]``, 1 for a flat feature vector).
        env_dims: leading dims of the agent batch that index environments (the root batch dims);
            ``None``: all agent-batch dims but the last.
        critic: default value target, the transform's frozen teacher (``bar phi``).
        value_key: out key of a TensorDictModule ``critic``.
        tensordict: the tensordict holding the observation (other in keys of TensorDictModule
            targets, e.g. the intruder mask, are read from it; it is never written).
        obs_key: where the observation lives in ``tensordict``.
        agent_mask: bool ``[*agent_shape]``, active agents (padded slots False).
        kappa_event: the unmasked kappa, broadcast to one agent's event shape.
        update_envs: bool ``[*env_shape]``: envs whose attack state may advance (a partial reset
            recomputes every env but keeps only the reset ones); None: all.
    """

    generator: torch.Generator | None = None
    event_dims: int = 1
    env_dims: int | None = None
    critic: Callable | None = None
    value_key: NestedKey | None = None
    tensordict: TensorDictBase | None = None
    obs_key: NestedKey = OBS_KEY
    agent_mask: torch.Tensor | None = None
    kappa_event: torch.Tensor | None = None
    update_envs: torch.Tensor | None = None

    def agent_shape(self, obs: torch.Tensor) -> torch.Size:
        return obs.shape[: obs.ndim - self.event_dims]

    def n_env_dims(self, obs: torch.Tensor) -> int:
        if self.env_dims is not None:
            return self.env_dims
        return max(len(self.agent_shape(obs)) - 1, 0)

    def active(self, obs: torch.Tensor) -> torch.Tensor:
        shape = self.agent_shape(obs)
        if self.agent_mask is None:
            return torch.ones(shape, dtype=torch.bool, device=obs.device)
        return self.agent_mask.expand(shape)


def gather_agents(ctx: AttackContext, need: torch.Tensor, exclude: Sequence[NestedKey] = ()) -> AttackContext | None:
    """The context of the agents where ``need`` (bool ``[*agent_shape]``), gathered into one ``[K]`` batch.

    Pair it with ``obs[need]`` and ``kappa[need]``. The tensordict keeps only the observation
    group's entries (less ``exclude``, keys inside the group), indexed by ``need``. Valid for
    per-agent (decentralised) models, whose ``Xi`` for one agent depends on that agent's entries
    only; stateful attacks, whose state is laid out per slot, cannot use it.

    Returns:
        the sub-batch's context (``env_dims=0``, no ``update_envs``), or ``None`` when the
        observation group is not batched over the agents (the attack must then see the whole batch).
    """
    sub = None
    if ctx.tensordict is not None:
        group = group_of(ctx.obs_key)
        node = ctx.tensordict.get(group) if group else ctx.tensordict
        if node.batch_size != need.shape:
            return None
        sub = (node.exclude(*exclude) if exclude else node)[need]
        if group:
            sub = TensorDict({group: sub}, batch_size=sub.batch_size, device=sub.device)
    agent_mask = None if ctx.agent_mask is None else ctx.agent_mask.expand(need.shape)[need]
    return AttackContext(generator=ctx.generator, event_dims=ctx.event_dims, env_dims=0, critic=ctx.critic,
                         value_key=ctx.value_key, tensordict=sub, obs_key=ctx.obs_key, agent_mask=agent_mask,
                         kappa_event=ctx.kappa_event)


# --------------------------------------------------------------------------- base
class Attack(nn.Module):
    """Base class. Subclasses implement :meth:`forward`; stateful ones the other hooks.

    Class attributes:
        name: registry name (see :data:`ATTACKS`).
        needs_grad: whether the attack differentiates a model (cannot run under inference mode).
        stateful: whether it keeps per-episode state (only usable inside an env, not in
            ``GPSSpoofTransform.forward`` on stored data).
    """

    name: ClassVar[str] = ""
    needs_grad: ClassVar[bool] = False
    stateful: ClassVar[bool] = False

    def forward(self, obs: torch.Tensor, kappa: torch.Tensor, ctx: AttackContext) -> torch.Tensor:
        """``Xi`` for every agent, ``|Xi - obs| <= kappa`` (``kappa`` broadcastable to ``obs``)."""
        raise NotImplementedError

    def corruption(
        self, prob: torch.Tensor, obs: torch.Tensor, kappa: torch.Tensor, ctx: AttackContext
    ) -> torch.Tensor:
        """Which agents observe ``Xi`` this step, bool ``[*agent_shape]``.

        Default: independently per agent and step with probability ``prob`` (``eq:r_contam``);
        ``prob`` broadcasts to the agent shape (a scalar, or ``[B, 1, ...]`` for per-env R).
        """
        u = _rand(ctx.agent_shape(obs), obs, ctx.generator)
        return u < prob

    def reset_state(self, env_mask: torch.Tensor | None = None) -> None:
        """New episode in the envs where ``env_mask`` (bool ``[*env_shape]``, None: all) is True."""

    def release(self, agent_mask: torch.Tensor) -> None:
        """The aircraft in the slots where ``agent_mask`` is True left (done); forget their state."""

    def extra_repr(self) -> str:
        return f"name={self.name!r}"


# --------------------------------------------------------------------------- registry
ATTACKS: dict[str, type[Attack]] = {}


def register_attack(cls: type[Attack]) -> type[Attack]:
    """Add an :class:`Attack` subclass to :data:`ATTACKS` under ``cls.name`` (usable as a decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, Attack)) or not cls.name:
        raise ValueError(f"register_attack: expected an Attack subclass with a name, got {cls!r}")
    ATTACKS[cls.name] = cls
    return cls


def make_attack(name: str | Attack, **kwargs) -> Attack:
    """Build an attack by registry name, e.g. ``make_attack("pgd", steps=20)``; an Attack passes through."""
    if isinstance(name, Attack):
        if kwargs:
            raise ValueError("make_attack: keyword arguments given with an Attack instance")
        return name
    try:
        cls = ATTACKS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown attack {name!r}; known: {sorted(ATTACKS)}") from None
    return cls(**kwargs)
