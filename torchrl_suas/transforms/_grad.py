"""Input gradients of a frozen model, safe inside collectors (``no_grad``) and leak-free.

The first-order adversary (``eq:first_order_adversarial_state``) needs ``grad_S V(S)``. TorchRL
collectors run the env under ``torch.no_grad()``, so the gradient is computed under
``torch.enable_grad()`` on a fresh leaf copy of the observation; ``torch.autograd.grad`` is taken
with respect to that leaf only, so model parameters never accumulate ``.grad`` and the graph is
freed before returning. ``torch.inference_mode()`` cannot be overridden this way: it raises.
"""

from __future__ import annotations

from typing import Callable

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torch import nn

__all__ = [
    "check_grad_available",
    "call_on_observation",
    "input_tensordict",
    "default_value_key",
    "read_value",
    "per_sample",
    "objective_and_grad",
]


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
