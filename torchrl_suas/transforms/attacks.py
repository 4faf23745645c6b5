"""Pluggable GPS attacks: each maps the true observation ``S`` to ``Xi`` in ``Omega(S)``.

Every attack respects the box of ``eq:uncertainty_set``, ``|Xi - S| <= kappa`` entrywise, on the
``kappa`` it is given; :class:`~torchrl_suas.transforms.GPSSpoofTransform` passes a kappa that is 0
on padded aircraft slots and absent intruder rows, so those entries are never changed.

========================  ==================================================================
name                      attack
========================  ==================================================================
``first_order``           the paper: ``Xi = S - kappa * sign(grad V(S))``
                          (``eq:first_order_adversarial_state`` / ``eq:nominal_teacher_adv_state``)
``pgd``                   k-step projected sign-gradient descent on the critic, random start
``policy_kl``             white-box PGD maximising ``KL(pi(.|S) || pi(.|Xi))`` (MAD, SA-PPO eval)
``uniform``, ``gaussian``  random noise clipped to the box
``drag_off``              persistent spoofing walking the position away (Limitation 1)
``shared_source``         one spoofer shifting every aircraft within its radius (correlated)
========================  ==================================================================

Whom the attacker differentiates: :class:`FirstOrderAttack` and :class:`PGDAttack` use the transform's
frozen teacher critic by default (the paper's setting) or any ``critic=`` given to them (e.g. the
evaluated policy's own critic, white-box); :class:`PolicyKLAttack` differentiates the ``policy=`` it is
given (the evaluated actor, white-box). White-box targets are held by reference and never frozen:
the gradient is taken with respect to the observation only, so their ``.grad`` stays untouched.

An attack is an ``nn.Module`` with three hooks (see :class:`Attack`): :meth:`Attack.corruption` draws
which agents are corrupted this step (iid ``Bernoulli(R)`` per agent, ``eq:r_contam``, unless the
attack has its own process), :meth:`Attack.forward` returns ``Xi`` for every agent, and
:meth:`Attack.reset_state` / :meth:`Attack.release` reset per-episode / per-slot state.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, ClassVar, Sequence

import torch
import torch.distributions as D
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torch import nn

from torchrl_suas.transforms._grad import (
    call_on_observation,
    default_value_key,
    input_tensordict,
    objective_and_grad,
    per_sample,
    read_value,
)
from torchrl_suas.transforms.kappa import AIRSPACE_POSITION_IDX
from torchrl_suas.transforms.keys import OBS_KEY

__all__ = [
    "AttackContext",
    "Attack",
    "FirstOrderAttack",
    "PGDAttack",
    "PolicyKLAttack",
    "UniformAttack",
    "GaussianAttack",
    "DragOffAttack",
    "SharedSourceAttack",
    "ATTACKS",
    "make_attack",
    "register_attack",
    "project",
    "first_order_xi",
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


def _hold(attack: nn.Module, name: str, target) -> None:
    """Keep a white-box target by reference, not as a submodule: the transform (and the env holding
    it) then never changes its train/eval mode, its device or its ``state_dict``; it stays the caller's."""
    object.__setattr__(attack, name, target)


class _CriticAttack(Attack):
    """An attack that differentiates a value function (the teacher unless ``critic`` is given)."""

    needs_grad = True

    def __init__(self, critic: Callable | None = None, value_key: NestedKey | None = None):
        super().__init__()
        _hold(self, "critic", critic)
        self.value_key = value_key

    def _value_fn(self, obs: torch.Tensor, ctx: AttackContext) -> Callable[[torch.Tensor], torch.Tensor]:
        critic, value_key = self.critic, self.value_key
        if critic is None:
            critic = ctx.critic
            value_key = value_key if value_key is not None else ctx.value_key
        if critic is None:
            raise ValueError(
                f"attack {self.name!r} differentiates a critic: pass teacher= to GPSSpoofTransform "
                "or critic= to the attack"
            )
        if value_key is None and isinstance(critic, TensorDictModuleBase):
            value_key = default_value_key(critic)
        agent_shape = ctx.agent_shape(obs)

        def value(x: torch.Tensor) -> torch.Tensor:
            out = call_on_observation(critic, x, ctx.tensordict, ctx.obs_key, agent_shape)
            return read_value(out, value_key)

        return value


def _keep_best(best, cand_xi, cand_score, event_dims, maximise: bool):
    """Per-sample running best iterate of a PGD loop."""
    if best is None:
        return cand_xi, cand_score
    best_xi, best_score = best
    better = cand_score > best_score if maximise else cand_score < best_score
    xi = torch.where(_event_view(better, event_dims), cand_xi, best_xi)
    return xi, torch.where(better, cand_score, best_score)


def _check_steps(steps: int, step_size: float | None) -> float:
    if not isinstance(steps, int) or isinstance(steps, bool) or steps < 1:
        raise ValueError(f"steps: must be an int >= 1, got {steps!r}")
    step_size = 2.5 / steps if step_size is None else float(step_size)
    if not step_size > 0:
        raise ValueError(f"step_size: must be > 0 (a multiple of kappa), got {step_size!r}")
    return step_size


# --------------------------------------------------------------------------- gradient attacks
class FirstOrderAttack(_CriticAttack):
    """The paper's closed form (Theorem 1, ``eq:first_order_adversarial_state``).

    ``Xi = S - kappa * sign(grad_S V(S))`` with one input gradient of the critic; with the frozen
    teacher this is ``eq:nominal_teacher_adv_state``. Exact for a critic affine on the box.

    Args:
        critic: value function to differentiate; ``None`` (default): the transform's teacher.
        value_key: out key of a TensorDictModule ``critic``.
    """

    name = "first_order"

    def forward(self, obs, kappa, ctx):
        _, grad = objective_and_grad(self._value_fn(obs, ctx), obs, "first_order attack")
        return first_order_xi(obs, grad, kappa)


class PGDAttack(_CriticAttack):
    """k-step projected sign-gradient descent on the critic (the iterative inner loop the paper avoids).

    ``Xi_0 ~ U(Omega(S))`` (or ``S``), ``Xi_{i+1} = Proj_Omega(Xi_i - alpha * sign(grad V(Xi_i)))``
    with ``alpha = step_size * kappa``. With ``keep_best`` the per-agent iterate of lowest value is
    returned (one extra critic evaluation).

    Args:
        critic, value_key: as :class:`FirstOrderAttack`.
        steps: k (default 10), one critic gradient each.
        step_size: alpha as a multiple of kappa (default ``2.5 / steps``).
        random_start: start from a uniform point of the box (default) or from ``S``.
        keep_best: return the best iterate per agent instead of the last.
    """

    name = "pgd"

    def __init__(self, critic=None, value_key=None, *, steps: int = 10, step_size: float | None = None,
                 random_start: bool = True, keep_best: bool = True):
        super().__init__(critic, value_key)
        self.step_size = _check_steps(steps, step_size)
        self.steps, self.random_start, self.keep_best = steps, bool(random_start), bool(keep_best)

    def forward(self, obs, kappa, ctx):
        value = self._value_fn(obs, ctx)
        agent_shape = ctx.agent_shape(obs)
        xi = uniform_in_box(obs, kappa, ctx.generator) if self.random_start else obs.clone()
        alpha, best = self.step_size * kappa, None
        for _ in range(self.steps):
            v, grad = objective_and_grad(value, xi, "pgd attack")
            if self.keep_best:
                best = _keep_best(best, xi, per_sample(v, agent_shape), ctx.event_dims, maximise=False)
            xi = project(xi - alpha * torch.sign(grad), obs, kappa)
        if not self.keep_best:
            return xi
        with torch.no_grad():
            v = per_sample(value(xi), agent_shape)
        return _keep_best(best, xi, v, ctx.event_dims, maximise=False)[0]

    def extra_repr(self) -> str:
        return f"steps={self.steps}, step_size={self.step_size:.4g}, random_start={self.random_start}"


def _categorical_logits(dist) -> torch.Tensor | None:
    if isinstance(dist, (D.Categorical, D.OneHotCategorical)):
        return dist.logits
    return None


def _kl(p, q) -> torch.Tensor:
    """``KL(p || q)``; from normalised logits for categorical policies, else ``kl_divergence``."""
    if isinstance(p, torch.Tensor):
        logq = q if isinstance(q, torch.Tensor) else _categorical_logits(q)
        logp, logq = torch.log_softmax(p, -1), torch.log_softmax(logq, -1)
        return (logp.exp() * (logp - logq)).sum(-1)
    return D.kl_divergence(p, q)


class PolicyKLAttack(Attack):
    """White-box attack on the deployed policy: PGD maximising ``KL(pi(.|S) || pi(.|Xi))``.

    The MAD attack used in SA-PPO's evaluation. ``Xi_0 ~ U(Omega(S))`` (the KL gradient vanishes at
    ``Xi = S``), then ``Xi_{i+1} = Proj_Omega(Xi_i + alpha * sign(grad KL))``.

    Args:
        policy: the actor. A TensorDictModule with ``get_dist`` (e.g. a ``ProbabilisticActor``); a
            TensorDictModule writing logits (read at ``logits_key``, default its first out key); or a
            callable on the observation tensor returning logits or a ``torch.distributions``
            object. Logits are those of a categorical policy.
        steps, step_size, random_start, keep_best: as :class:`PGDAttack` (maximising).
        logits_key: where a TensorDictModule without ``get_dist`` writes its logits.
    """

    name = "policy_kl"
    needs_grad = True

    def __init__(self, policy: Callable, *, steps: int = 10, step_size: float | None = None,
                 random_start: bool = True, keep_best: bool = True, logits_key: NestedKey | None = None):
        super().__init__()
        if policy is None or not callable(policy):
            raise ValueError("policy_kl attack: policy= must be a module returning logits or a distribution")
        _hold(self, "policy", policy)
        self.step_size = _check_steps(steps, step_size)
        self.steps, self.random_start, self.keep_best = steps, bool(random_start), bool(keep_best)
        self.logits_key = logits_key

    def _dist(self, x: torch.Tensor, ctx: AttackContext):
        """Logits (categorical) or a distribution of ``pi(.|x)``."""
        policy, agent_shape = self.policy, ctx.agent_shape(x)
        if isinstance(policy, TensorDictModuleBase):
            if hasattr(policy, "get_dist"):
                dist = policy.get_dist(input_tensordict(policy, x, ctx.tensordict, ctx.obs_key, agent_shape))
                logits = _categorical_logits(dist)
                return dist if logits is None else logits
            out = call_on_observation(policy, x, ctx.tensordict, ctx.obs_key, agent_shape)
            return out.get(self.logits_key if self.logits_key is not None else policy.out_keys[0])
        out = policy(x)
        logits = _categorical_logits(out) if isinstance(out, D.Distribution) else out
        return out if logits is None else logits

    def forward(self, obs, kappa, ctx):
        agent_shape = ctx.agent_shape(obs)
        with torch.no_grad():
            clean = self._dist(obs, ctx)
        if isinstance(clean, torch.Tensor):
            clean = clean.detach()

        def kl(x):
            return per_sample(_kl(clean, self._dist(x, ctx)), agent_shape)

        xi = uniform_in_box(obs, kappa, ctx.generator) if self.random_start else obs.clone()
        alpha, best = self.step_size * kappa, None
        for _ in range(self.steps):
            score, grad = objective_and_grad(kl, xi, "policy_kl attack")
            if self.keep_best:
                best = _keep_best(best, xi, score, ctx.event_dims, maximise=True)
            xi = project(xi + alpha * torch.sign(grad), obs, kappa)
        if not self.keep_best:
            return xi
        with torch.no_grad():
            score = kl(xi)
        return _keep_best(best, xi, score, ctx.event_dims, maximise=True)[0]

    def extra_repr(self) -> str:
        return f"steps={self.steps}, step_size={self.step_size:.4g}, random_start={self.random_start}"


# --------------------------------------------------------------------------- random attacks
class UniformAttack(Attack):
    """Random noise uniform in the box: ``Xi = S + kappa * U(-1, 1)``."""

    name = "uniform"

    def forward(self, obs, kappa, ctx):
        return uniform_in_box(obs, kappa, ctx.generator)


class GaussianAttack(Attack):
    """Gaussian noise clipped to the box: ``Xi = Proj_Omega(S + sigma * kappa * N(0, 1))``.

    Args:
        sigma: standard deviation as a multiple of kappa (default 0.5).
    """

    name = "gaussian"

    def __init__(self, sigma: float = 0.5):
        super().__init__()
        if not float(sigma) >= 0:
            raise ValueError(f"sigma: must be >= 0 (a multiple of kappa), got {sigma!r}")
        self.sigma = float(sigma)

    def forward(self, obs, kappa, ctx):
        return project(obs + self.sigma * kappa * _randn(obs.shape, obs, ctx.generator), obs, kappa)

    def extra_repr(self) -> str:
        return f"sigma={self.sigma}"


# --------------------------------------------------------------------------- persistent attacks
def _position_index(position_idx: Sequence[int]) -> torch.Tensor:
    idx = torch.as_tensor(list(position_idx), dtype=torch.long)
    if idx.ndim != 1 or idx.numel() == 0 or (idx < 0).any() or len(set(idx.tolist())) != idx.numel():
        raise ValueError(f"position_idx: expected distinct non-negative feature indices, got {position_idx!r}")
    return idx


def _check_positive(name: str, value, allow_none: bool = False, allow_zero: bool = False):
    if value is None and allow_none:
        return None
    value = float(value)
    if not (value > 0 or (allow_zero and value == 0)) or value != value or value == float("inf"):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    return value


def _position_delta(obs: torch.Tensor, idx: torch.Tensor, own: torch.Tensor, rel: torch.Tensor | None):
    """A ``delta`` like ``obs``: ``own [*A, P]`` on row 0 (or the flat event) and ``rel [*A, m, P]`` on rows 1..m."""
    delta = torch.zeros_like(obs)
    idx = idx.to(obs.device)
    if rel is None:
        delta[..., idx] = own
    else:
        delta[..., 0, idx] = own
        delta[..., 1:, idx] = rel
    return delta


class DragOffAttack(Attack):
    """Persistent drag-off spoofing (the paper's Limitation 1), not covered by ``eq:r_contam``.

    Each step a free (not captured) active agent is captured with probability R. A captured agent's
    reported position walks away from the truth along a direction committed at capture (uniform on
    the unit sphere of the position components): at the k-th captured step (k = 1 at capture) the
    offset is ``u * min(rate * dt * k, cap)``. The agent stays captured for ``duration`` steps, then
    is released (offset back to 0) and may be captured again. The walk is smooth and self-consistent:
    nothing is resampled while captured. ``Xi`` equals ``S`` for agents not captured.

    Layout: for a flat event ``[F]`` the offset is added to features ``position_idx``. For a row
    event ``[1+m, F]`` (``AirspaceEnv``) it is added to the ownship row 0, and, with
    ``relative_rows``, subtracted from the intruder rows, which hold positions relative to the
    ownship (intruder broadcasts are unaffected: ``x_j - (x_o + offset)``).

    State (per agent slot) lives in the attack, hence in the transform; :meth:`reset_state` clears it
    per episode, :meth:`release` per slot (padded or finished aircraft).

    Args:
        rate: walk-off speed in observation units per second (default 2 m/s).
        cap: maximum walked distance (default None: the smallest kappa of the position features of
            the agent's own row, so the default walk never leaves the box). The result is projected
            onto the box in any case.
        duration: captured steps per capture (default 60).
        dt: seconds per env step (default 1, as ``AirspaceEnv``).
        position_idx: position features (default ``(0, 1)``: x, y).
        relative_rows: shift rows 1..m by ``-offset`` in a row layout (default True).
    """

    name = "drag_off"
    stateful = True

    def __init__(self, rate: float = 2.0, cap: float | None = None, duration: int = 60, dt: float = 1.0,
                 position_idx: Sequence[int] = AIRSPACE_POSITION_IDX, relative_rows: bool = True):
        super().__init__()
        self.rate = _check_positive("rate", rate)
        self.cap = _check_positive("cap", cap, allow_none=True, allow_zero=True)
        if not isinstance(duration, int) or isinstance(duration, bool) or duration < 1:
            raise ValueError(f"duration: must be an int >= 1 (steps), got {duration!r}")
        self.duration, self.dt = duration, _check_positive("dt", dt)
        self.register_buffer("position_idx", _position_index(position_idx), persistent=False)
        self.relative_rows = bool(relative_rows)
        self._remaining = self._elapsed = self._direction = None

    def _ensure_state(self, agent_shape: torch.Size, like: torch.Tensor) -> None:
        if self._remaining is not None and self._remaining.shape == agent_shape \
                and self._remaining.device == like.device:
            return
        p = self.position_idx.numel()
        self._remaining = torch.zeros(agent_shape, dtype=torch.long, device=like.device)
        self._elapsed = torch.zeros_like(self._remaining)
        self._direction = torch.zeros(*agent_shape, p, dtype=like.dtype, device=like.device)

    def _clear(self, mask: torch.Tensor) -> None:
        self._remaining = torch.where(mask, 0, self._remaining)
        self._elapsed = torch.where(mask, 0, self._elapsed)

    @property
    def captured(self) -> torch.Tensor | None:
        """bool ``[*agent_shape]``: currently captured agents (None before the first step)."""
        return None if self._elapsed is None else self._elapsed > 0

    def corruption(self, prob, obs, kappa, ctx):
        """Advance the capture process one step; returns the captured agents (flag)."""
        agent_shape = ctx.agent_shape(obs)
        self._ensure_state(agent_shape, obs)
        old = (self._remaining, self._elapsed, self._direction)
        active = ctx.active(obs)
        self._clear(~active)
        free = (self._remaining == 0) & active
        onset = free & (_rand(agent_shape, obs, ctx.generator) < prob)
        u = _randn((*agent_shape, self.position_idx.numel()), obs, ctx.generator)
        u = u / u.norm(dim=-1, keepdim=True).clamp_min(1e-12)
        self._direction = torch.where(onset[..., None], u, self._direction)
        self._remaining = torch.where(onset, self.duration, self._remaining)
        self._elapsed = torch.where(onset, 0, self._elapsed)
        captured = self._remaining > 0
        # this step is the k-th captured step: k = elapsed + 1
        self._elapsed = torch.where(captured, self._elapsed + 1, 0)
        self._remaining = torch.where(captured, self._remaining - 1, 0)
        if ctx.update_envs is not None:  # keep the state of envs whose step is discarded
            keep = ~ctx.update_envs.to(obs.device)
            keep = keep.reshape((*keep.shape, *([1] * (len(agent_shape) - keep.ndim)))).expand(agent_shape)
            self._remaining = torch.where(keep, old[0], self._remaining)
            self._elapsed = torch.where(keep, old[1], self._elapsed)
            self._direction = torch.where(keep[..., None], old[2], self._direction)
        return captured

    def offset(self, kappa: torch.Tensor, event_dims: int) -> torch.Tensor:
        """Current offset ``[*agent_shape, P]`` (0 for agents not captured)."""
        idx = self.position_idx.to(kappa.device)
        own_kappa = kappa[..., 0, :] if event_dims == 2 else kappa
        cap = own_kappa[..., idx].amin(-1) if self.cap is None else torch.full_like(own_kappa[..., 0], self.cap)
        dist = torch.minimum(self.rate * self.dt * self._elapsed.to(kappa.dtype), cap)
        return self._direction * dist[..., None]

    def forward(self, obs, kappa, ctx):
        if ctx.event_dims not in (1, 2):
            raise ValueError(f"drag_off attack: expects a flat [F] or row [1+m, F] event, got {ctx.event_dims} dims")
        agent_shape = ctx.agent_shape(obs)
        self._ensure_state(agent_shape, obs)
        kappa_full = kappa.expand(obs.shape)
        off = self.offset(kappa_full, ctx.event_dims)
        rel = None
        if ctx.event_dims == 2:
            rel = (-off if self.relative_rows else torch.zeros_like(off)).unsqueeze(-2)
            rel = rel.expand(*agent_shape, obs.shape[-2] - 1, off.shape[-1])
        return project(obs + _position_delta(obs, self.position_idx, off, rel), obs, kappa)

    def reset_state(self, env_mask=None):
        if self._remaining is None:
            return
        if env_mask is None:
            self._clear(torch.ones_like(self._remaining, dtype=torch.bool))
            return
        env_mask = env_mask.to(self._remaining.device)
        view = env_mask.reshape((*env_mask.shape, *([1] * (self._remaining.ndim - env_mask.ndim))))
        self._clear(view.expand(self._remaining.shape))

    def release(self, agent_mask):
        if self._remaining is not None:
            self._clear(agent_mask.to(self._remaining.device).expand(self._remaining.shape))

    def extra_repr(self) -> str:
        return f"rate={self.rate}, cap={self.cap}, duration={self.duration}, dt={self.dt}"


class SharedSourceAttack(Attack):
    """One spoofer per airspace whose offset corrupts every aircraft inside its radius, consistently.

    Airspace-specific (row event ``[1+m, F]``: row 0 the ownship's absolute ``x, y``, rows 1..m the
    intruders' positions relative to the ownship). With spoofer position ``p``, radius ``r`` and
    offset ``o``, an aircraft at true position ``q`` reports ``q + o * [|q - p| <= r]``. Hence for an
    ownship ``o_own = o * [own inside]`` shifts row 0, and for an intruder j the relative row shifts
    by ``o_j - o_own`` (its broadcast and the ownship's own fix are both spoofed). This is correlated
    across agents: every observer sees the same spoofed broadcast of an aircraft.

    Clip: the result is projected onto the box. With the default offset norm (the smallest position
    kappa of the ownship row) every shift satisfies ``|shift| <= kappa`` already, so the clip never
    acts and consistency is exact; a larger user ``offset`` is clipped entrywise, which then breaks
    exact consistency for those entries (``|Xi - S| <= kappa`` takes precedence).

    Corruption: the spoofer of each airspace transmits at a step with probability R (one draw per
    env, ``eq:r_contam`` at the airspace level); an agent is flagged corrupted when the spoofer
    transmits and the agent or one of its observed intruders is inside the radius. ``Xi`` is the
    observation with the spoofer transmitting.

    State per env, set at the first step of each episode: the position (``position``, or by
    default the true position of a uniformly chosen active aircraft, so the spoofer sits in the
    traffic) and the offset (``offset``, or a uniform direction times ``offset_norm``).

    Args:
        radius: spoofer radius (m, default 1000).
        position: fixed spoofer position ``[2]`` or ``[*env_shape, 2]``; None: drawn per episode.
        offset: fixed offset ``[2]`` or ``[*env_shape, 2]``; None: drawn per episode.
        offset_norm: norm of a drawn offset (default: the smallest position kappa of row 0).
        position_idx: the x, y features (default ``(0, 1)``).
    """

    name = "shared_source"
    stateful = True

    def __init__(self, radius: float = 1000.0, position=None, offset=None, offset_norm: float | None = None,
                 position_idx: Sequence[int] = AIRSPACE_POSITION_IDX):
        super().__init__()
        self.radius = _check_positive("radius", radius)
        self.register_buffer("position_idx", _position_index(position_idx), persistent=False)
        if self.position_idx.numel() != 2:
            raise ValueError("shared_source attack: position_idx must name the two features x, y")
        self.fixed_position = None if position is None else torch.as_tensor(position, dtype=torch.float32)
        self.fixed_offset = None if offset is None else torch.as_tensor(offset, dtype=torch.float32)
        for name, t in (("position", self.fixed_position), ("offset", self.fixed_offset)):
            if t is not None and (t.shape[-1:] != (2,) or not torch.isfinite(t).all()):
                raise ValueError(f"shared_source attack: {name} must be finite with last dim 2, got {t!r}")
        self.offset_norm = _check_positive("offset_norm", offset_norm, allow_none=True, allow_zero=True)
        self._pos = self._off = self._fresh = None

    # state ---------------------------------------------------------------
    def _ensure_state(self, env_shape: torch.Size, like: torch.Tensor) -> None:
        if self._fresh is not None and self._fresh.shape == env_shape and self._fresh.device == like.device:
            return
        self._pos = torch.zeros(*env_shape, 2, dtype=like.dtype, device=like.device)
        self._off = torch.zeros_like(self._pos)
        self._fresh = torch.ones(env_shape, dtype=torch.bool, device=like.device)

    def _init_fresh(self, obs: torch.Tensor, ctx: AttackContext) -> None:
        agent_shape, e = ctx.agent_shape(obs), ctx.n_env_dims(obs)
        env_shape = agent_shape[:e]
        self._ensure_state(env_shape, obs)
        if not self._fresh.any():
            return
        own = obs[..., 0, :][..., self.position_idx.to(obs.device)].reshape(*env_shape, -1, 2)
        active = ctx.active(obs).reshape(*env_shape, -1)
        if self.fixed_position is not None:
            pos = self.fixed_position.to(obs).expand(*env_shape, 2)
            placed = torch.ones(env_shape, dtype=torch.bool, device=obs.device)
        else:
            score = torch.where(active, _rand(active.shape, obs, ctx.generator), -1.0)
            pick = score.argmax(-1, keepdim=True)
            pos = own.gather(-2, pick[..., None].expand(*env_shape, 1, 2)).squeeze(-2)
            placed = active.any(-1)
        if self.fixed_offset is not None:
            off = self.fixed_offset.to(obs).expand(*env_shape, 2)
        else:
            norm = self.offset_norm
            if norm is None:
                norm = float(ctx.kappa_event[0, self.position_idx].min()) if ctx.kappa_event is not None else 0.0
            u = _randn((*env_shape, 2), obs, ctx.generator)
            off = norm * u / u.norm(dim=-1, keepdim=True).clamp_min(1e-12)
        init = self._fresh & placed
        self._pos = torch.where(init[..., None], pos, self._pos)
        self._off = torch.where(init[..., None], off, self._off)
        self._fresh = self._fresh & ~init

    def _geometry(self, obs: torch.Tensor, ctx: AttackContext):
        """``(own_inside [*A], intruder_inside [*A, m], offset [*A, 2] broadcastable)``."""
        agent_shape, e = ctx.agent_shape(obs), ctx.n_env_dims(obs)
        view = (*agent_shape[:e], *([1] * (len(agent_shape) - e)), 2)
        pos, off = self._pos.reshape(view), self._off.reshape(view)
        # a spoofer not yet placed (no active aircraft this episode) transmits nothing
        off = torch.where(self._fresh.reshape(view[:-1])[..., None], 0.0, off)
        idx = self.position_idx.to(obs.device)
        own = obs[..., 0, :][..., idx]
        intr = own.unsqueeze(-2) + obs[..., 1:, :][..., idx]
        own_in = (own - pos).norm(dim=-1) <= self.radius
        intr_in = (intr - pos.unsqueeze(-2)).norm(dim=-1) <= self.radius
        return own_in, intr_in, off

    # hooks ----------------------------------------------------------------
    def corruption(self, prob, obs, kappa, ctx):
        self._check_layout(ctx)
        self._init_fresh(obs, ctx)
        agent_shape, e = ctx.agent_shape(obs), ctx.n_env_dims(obs)
        own_in, intr_in, _ = self._geometry(obs, ctx)
        real = (kappa.expand(obs.shape)[..., 1:, :][..., self.position_idx.to(obs.device)] > 0).any(-1)
        affected = own_in | (intr_in & real).any(-1)
        transmits = _rand((*agent_shape[:e], *([1] * (len(agent_shape) - e))), obs, ctx.generator) < prob
        return transmits & affected & ctx.active(obs) & ~self._fresh.reshape(transmits.shape)

    def forward(self, obs, kappa, ctx):
        self._check_layout(ctx)
        self._init_fresh(obs, ctx)
        own_in, intr_in, off = self._geometry(obs, ctx)
        own_shift = own_in[..., None].to(obs.dtype) * off
        rel_shift = intr_in[..., None].to(obs.dtype) * off.unsqueeze(-2) - own_shift.unsqueeze(-2)
        return project(obs + _position_delta(obs, self.position_idx, own_shift, rel_shift), obs, kappa)

    def _check_layout(self, ctx: AttackContext) -> None:
        if ctx.event_dims != 2:
            raise ValueError("shared_source attack: needs the airspace row layout [1+m, F] (event_dims=2)")

    def reset_state(self, env_mask=None):
        if self._fresh is None:
            return
        if env_mask is None:
            self._fresh = torch.ones_like(self._fresh)
        else:
            self._fresh = self._fresh | env_mask.to(self._fresh.device).reshape(self._fresh.shape)

    @property
    def spoofer(self) -> tuple[torch.Tensor, torch.Tensor] | None:
        """``(position [*env_shape, 2], offset [*env_shape, 2])`` of the current episode."""
        return None if self._pos is None else (self._pos, self._off)

    def extra_repr(self) -> str:
        return f"radius={self.radius}, offset_norm={self.offset_norm}"


# --------------------------------------------------------------------------- registry
ATTACKS: dict[str, type[Attack]] = {}


def register_attack(cls: type[Attack]) -> type[Attack]:
    """Add an :class:`Attack` subclass to :data:`ATTACKS` under ``cls.name`` (usable as a decorator)."""
    if not (isinstance(cls, type) and issubclass(cls, Attack)) or not cls.name:
        raise ValueError(f"register_attack: expected an Attack subclass with a name, got {cls!r}")
    ATTACKS[cls.name] = cls
    return cls


for _cls in (FirstOrderAttack, PGDAttack, PolicyKLAttack, UniformAttack, GaussianAttack,
             DragOffAttack, SharedSourceAttack):
    register_attack(_cls)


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
