"""Gradient attacks (:class:`FirstOrderAttack`, :class:`PGDAttack`, :class:`PolicyKLAttack`) and the
input gradients they take.

The input gradients of a frozen model are safe inside collectors (``no_grad``) and leak-free.

The first-order adversary (``eq:first_order_adversarial_state``) needs ``grad_S V(S)``. TorchRL
collectors run the env under ``torch.no_grad()``, so the gradient is computed under
``torch.enable_grad()`` on a fresh leaf copy of the observation; ``torch.autograd.grad`` is taken
with respect to that leaf only, so model parameters never accumulate ``.grad`` and the graph is
freed before returning. ``torch.inference_mode()`` cannot be overridden this way: it raises.
"""

from __future__ import annotations

from typing import Callable

import torch
import torch.distributions as D
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torch import nn

from torchrl_suas.transforms.attacks.base import (
    Attack,
    AttackContext,
    _event_view,
    first_order_xi,
    project,
    uniform_in_box,
)

__all__ = [
    "FirstOrderAttack",
    "PGDAttack",
    "PolicyKLAttack",
    "check_grad_available",
    "call_on_observation",
    "input_tensordict",
    "default_value_key",
    "read_value",
    "per_sample",
    "objective_and_grad",
    "policy_output",
    "sign_pgd",
    "freeze",
]


# --------------------------------------------------------------------------- input gradients
def check_grad_available(who: str) -> None:
    """Raise a clear ``RuntimeError`` under ``torch.inference_mode()``."""
    if torch.is_inference_mode_enabled():
        raise RuntimeError(
            f"{who} needs the input gradient of a model (eq:first_order_adversarial_state), which "
            "cannot be computed under torch.inference_mode(). Run the env under torch.no_grad() "
            "instead (TorchRL collectors do), or use a gradient-free attack ('uniform', 'gaussian', "
            "'drag_off', 'shared_source')."
        )


def default_value_key(module: TensorDictModuleBase) -> NestedKey:
    """The value key of a TensorDictModule critic: an out key ending in ``"state_value"``, else the last."""
    out_keys = list(module.out_keys)
    if not out_keys:
        raise ValueError(f"{type(module).__name__} has no out_keys to read a value from")
    for key in out_keys:
        leaf = key[-1] if isinstance(key, tuple) else key
        if leaf == "state_value":
            return key
    return out_keys[-1]


def call_on_observation(
    module: Callable,
    obs: torch.Tensor,
    tensordict: TensorDictBase | None,
    obs_key: NestedKey,
    agent_shape: torch.Size,
):
    """Run ``module`` on ``obs``: a TensorDictModule on a copy of ``tensordict`` with ``obs`` at ``obs_key``.

    The copy is ``tensordict.select(*module.in_keys)`` (new containers, shared leaves), so the
    caller's tensordict is never written. Other in keys (e.g. the intruder mask) are read from it.
    A plain callable is called on the tensor.
    """
    if isinstance(module, TensorDictModuleBase):
        return module(input_tensordict(module, obs, tensordict, obs_key, agent_shape))
    return module(obs)


def input_tensordict(
    module: TensorDictModuleBase,
    obs: torch.Tensor,
    tensordict: TensorDictBase | None,
    obs_key: NestedKey,
    agent_shape: torch.Size,
) -> TensorDictBase:
    """A new tensordict with ``module``'s in keys from ``tensordict`` and ``obs`` at ``obs_key``."""
    if tensordict is None:
        sub = TensorDict({}, batch_size=agent_shape, device=obs.device)
    else:
        sub = tensordict.select(*module.in_keys, strict=False)
    sub.set(obs_key, obs)
    return sub


def read_value(out, value_key: NestedKey | None) -> torch.Tensor:
    """The value tensor from a module output (a tensor, or a tensordict read at ``value_key``)."""
    if isinstance(out, TensorDictBase):
        if value_key is None:
            raise ValueError("a TensorDictModule critic needs a value_key")
        value = out.get(value_key, None)
        if value is None:
            raise KeyError(f"the critic wrote no {value_key!r} (its out_keys: {list(out.keys(True, True))}); "
                           "pass the key it writes as value_key=")
        return value
    if not isinstance(out, torch.Tensor):
        raise TypeError(f"expected the critic to return a tensor or a tensordict, got {type(out).__name__}")
    return out


def per_sample(value: torch.Tensor, agent_shape: torch.Size) -> torch.Tensor:
    """Reduce a per-sample output ``[*agent_shape, ...]`` to ``[*agent_shape]`` (sum of trailing dims)."""
    n = len(agent_shape)
    if value.shape[:n] != agent_shape:
        raise ValueError(
            f"expected one value per agent, shape [{', '.join(map(str, agent_shape))}, ...], got "
            f"{list(value.shape)}; the attack needs a per-agent (decentralised) model"
        )
    return value.reshape(*agent_shape, -1).sum(-1)


def objective_and_grad(
    fn: Callable[[torch.Tensor], torch.Tensor], obs: torch.Tensor, who: str
) -> tuple[torch.Tensor, torch.Tensor]:
    """``(fn(obs).detach(), d sum(fn(obs)) / d obs)`` without touching any parameter's ``.grad``.

    Samples are independent (one decentralised model call per agent), so the gradient of the sum is
    the stack of per-sample input gradients.
    """
    check_grad_available(who)
    with torch.enable_grad():
        leaf = obs.detach().clone().requires_grad_(True)
        out = fn(leaf)
        if not out.requires_grad:
            raise RuntimeError(
                f"{who}: the model output does not depend differentiably on the observation "
                "(it was detached, or the model reads another key)"
            )
        (grad,) = torch.autograd.grad(out.sum(), leaf, allow_unused=True)
    if grad is None:
        grad = torch.zeros_like(obs)
    # sign(NaN) = NaN and sign(0) = 0: a broken model would switch the attack off unseen
    for what, t in (("value", out), ("input gradient", grad)):
        if not torch.isfinite(t).all():
            raise FloatingPointError(f"{who}: the model's {what} is not finite on {int((~torch.isfinite(t)).sum())} "
                                     "entries (non-finite weights or inputs?)")
    return out.detach(), grad


def freeze(module: nn.Module) -> nn.Module:
    """Frozen teacher (``bar phi`` of ``eq:nominal_teacher_adv_state``): no grad, eval mode."""
    module.requires_grad_(False)
    module.eval()
    return module


# --------------------------------------------------------------------------- white-box targets, critic base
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


def sign_pgd(score: Callable[[torch.Tensor], torch.Tensor], obs: torch.Tensor, kappa: torch.Tensor,
             xi: torch.Tensor, ctx: AttackContext, *, steps: int, step_size: float, keep_best: bool,
             maximise: bool, who: str) -> torch.Tensor:
    """Projected sign-gradient steps on a per-sample ``score`` (``[*agent_shape]``) over ``Omega(S)``.

    ``Xi_{i+1} = Proj_Omega(Xi_i +- alpha * sign(grad score(Xi_i)))`` from ``Xi_0 = xi``, with
    ``alpha = step_size * kappa``, ascending if ``maximise``. With ``keep_best`` the per-sample
    iterate of best score is returned (one extra evaluation), else the last.
    """
    alpha, best = step_size * kappa, None
    for _ in range(steps):
        value, grad = objective_and_grad(score, xi, who)
        if keep_best:
            best = _keep_best(best, xi, value, ctx.event_dims, maximise=maximise)
        step = alpha * torch.sign(grad)
        xi = project(xi + step if maximise else xi - step, obs, kappa)
    if not keep_best:
        return xi
    with torch.no_grad():
        value = score(xi)
    return _keep_best(best, xi, value, ctx.event_dims, maximise=maximise)[0]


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
        value, agent_shape = self._value_fn(obs, ctx), ctx.agent_shape(obs)
        xi = uniform_in_box(obs, kappa, ctx.generator) if self.random_start else obs.clone()
        return sign_pgd(lambda x: per_sample(value(x), agent_shape), obs, kappa, xi, ctx, steps=self.steps,
                        step_size=self.step_size, keep_best=self.keep_best, maximise=False, who="pgd attack")

    def extra_repr(self) -> str:
        return f"steps={self.steps}, step_size={self.step_size:.4g}, random_start={self.random_start}"


def _categorical_logits(dist) -> torch.Tensor | None:
    if isinstance(dist, (D.Categorical, D.OneHotCategorical)):
        return dist.logits
    return None


def policy_output(policy: Callable, x: torch.Tensor, ctx: AttackContext, logits_key: NestedKey | None = None):
    """Logits (a categorical policy) or the distribution of ``pi(.|x)``.

    ``policy`` is a TensorDictModule with ``get_dist`` (e.g. a ``ProbabilisticActor``), a
    TensorDictModule writing logits (read at ``logits_key``, default its first out key), or a
    callable on the observation tensor returning logits or a ``torch.distributions`` object.
    """
    agent_shape = ctx.agent_shape(x)
    if isinstance(policy, TensorDictModuleBase):
        if hasattr(policy, "get_dist"):
            dist = policy.get_dist(input_tensordict(policy, x, ctx.tensordict, ctx.obs_key, agent_shape))
            logits = _categorical_logits(dist)
            return dist if logits is None else logits
        out = call_on_observation(policy, x, ctx.tensordict, ctx.obs_key, agent_shape)
        return out.get(logits_key if logits_key is not None else policy.out_keys[0])
    out = policy(x)
    logits = _categorical_logits(out) if isinstance(out, D.Distribution) else out
    return out if logits is None else logits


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
        return policy_output(self.policy, x, ctx, self.logits_key)

    def forward(self, obs, kappa, ctx):
        agent_shape = ctx.agent_shape(obs)
        with torch.no_grad():
            clean = self._dist(obs, ctx)
        if isinstance(clean, torch.Tensor):
            clean = clean.detach()

        def kl(x):
            return per_sample(_kl(clean, self._dist(x, ctx)), agent_shape)

        xi = uniform_in_box(obs, kappa, ctx.generator) if self.random_start else obs.clone()
        return sign_pgd(kl, obs, kappa, xi, ctx, steps=self.steps, step_size=self.step_size,
                        keep_best=self.keep_best, maximise=True, who="policy_kl attack")

    def extra_repr(self) -> str:
        return f"steps={self.steps}, step_size={self.step_size:.4g}, random_start={self.random_start}"

