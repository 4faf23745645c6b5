"""Targeted attacks on the actor: ``Xi`` in ``Omega(S)`` that pushes the policy towards a chosen action.

- :class:`TargetedPolicyAttack`: projected sign-gradient ascent on ``log pi(a* | Xi)``, for a target
  action ``a*`` per agent read from the tensordict. It is the realisation step of PA-AD (Sun et al.,
  2022, "Who is the strongest enemy?"): with a discrete action space, pushing the victim towards the
  action the attacker wants is the policy perturbation that the box allows.
- :class:`DirectorAttack` (``pa_ad``): the learned adversary. A *director*, a policy on the true state
  ``S`` trained by the ``adversary`` recipe (:func:`~torchrl_suas.training.phases.train_adversary`) to
  maximise the victim's separation losses, draws ``a*``; the targeted attack realises it. Unlike the
  gradient attacks of :mod:`~torchrl_suas.transforms.attacks.gradient`, which take one local step
  against a value or a KL, the director chooses *which* wrong action to induce, and when, from
  experience of whole episodes (the learned, "optimal" adversary of ATLA and PA-AD).

Both differentiate the evaluated policy's actor (white box) and read any other in keys of a
TensorDictModule (e.g. the intruder mask) from the tensordict, as
:class:`~torchrl_suas.transforms.attacks.PolicyKLAttack` does.
"""

from __future__ import annotations

from typing import Callable

import torch
from tensordict.utils import NestedKey

from torchrl_suas.envs.keys import ACTION_KEY
from torchrl_suas.transforms.attacks.base import Attack, AttackContext
from torchrl_suas.transforms.attacks.gradient import _check_steps, _hold, policy_output, sign_pgd

__all__ = ["TargetedPolicyAttack", "DirectorAttack"]


def _logits(policy: Callable, x: torch.Tensor, ctx: AttackContext, logits_key: NestedKey | None, who: str):
    out = policy_output(policy, x, ctx, logits_key)
    if not isinstance(out, torch.Tensor):
        raise TypeError(f"{who}: needs a categorical policy (logits), got {type(out).__name__}")
    return out


class TargetedPolicyAttack(Attack):
    """``Xi = argmax log pi(a* | Xi)`` over ``Omega(S)`` by projected sign-gradient ascent from ``S``.

    ``Xi_0 = S``, ``Xi_{i+1} = Proj_Omega(Xi_i + alpha * sign(grad_Xi log pi(a* | Xi_i)))``, with
    ``alpha = step_size * kappa``; the iterate of highest ``log pi(a*)`` is returned per agent.

    Args:
        policy: the attacked actor (categorical), as :class:`~torchrl_suas.transforms.attacks.PolicyKLAttack`'s.
        target_key: where the tensordict of the context holds ``a*`` (int ``[*agent_shape]``).
        steps: gradient steps (default 5); step_size: alpha as a multiple of kappa (default ``2.5 / steps``).
        logits_key: where a TensorDictModule without ``get_dist`` writes its logits.
    """

    name = "policy_target"
    needs_grad = True

    def __init__(self, policy: Callable, *, target_key: NestedKey = ACTION_KEY, steps: int = 5,
                 step_size: float | None = None, logits_key: NestedKey | None = None):
        super().__init__()
        if policy is None or not callable(policy):
            raise ValueError(f"{self.name} attack: policy= must be a module returning logits or a distribution")
        _hold(self, "policy", policy)
        self.step_size = _check_steps(steps, step_size)
        self.steps, self.target_key, self.logits_key = steps, target_key, logits_key

    def target(self, obs: torch.Tensor, ctx: AttackContext) -> torch.Tensor:
        """``a*`` per agent, int ``[*agent_shape]``."""
        target = None if ctx.tensordict is None else ctx.tensordict.get(self.target_key, None)
        if target is None:
            raise KeyError(f"{self.name} attack: no target action at {self.target_key!r} in the tensordict")
        return target.reshape(ctx.agent_shape(obs))

    def forward(self, obs, kappa, ctx):
        target = self.target(obs, ctx).long().unsqueeze(-1)

        def log_prob(x):
            logits = _logits(self.policy, x, ctx, self.logits_key, f"{self.name} attack")
            return torch.log_softmax(logits, -1).gather(-1, target).squeeze(-1)

        return sign_pgd(log_prob, obs, kappa, obs.detach().clone(), ctx, steps=self.steps, step_size=self.step_size,
                        keep_best=True, maximise=True, who=f"{self.name} attack")

    def extra_repr(self) -> str:
        return f"name={self.name!r}, steps={self.steps}, step_size={self.step_size:.4g}"


class DirectorAttack(TargetedPolicyAttack):
    """PA-AD's learned adversary: ``a* ~ director(S)``, then :class:`TargetedPolicyAttack` towards it.

    The director is a categorical policy on the true observation (the actor of a checkpoint of the
    ``adversary`` recipe, trained against this ``policy``); ``a*`` is drawn from it with the
    transform's generator (the stochastic policy it was trained as), so a sweep is reproducible.

    Args:
        director: the director's actor (same observation and action space as ``policy``).
        policy, steps, step_size, logits_key: as :class:`TargetedPolicyAttack`.
    """

    name = "pa_ad"

    def __init__(self, director: Callable, policy: Callable, *, steps: int = 5, step_size: float | None = None,
                 logits_key: NestedKey | None = None):
        super().__init__(policy, steps=steps, step_size=step_size, logits_key=logits_key)
        if director is None or not callable(director):
            raise ValueError("pa_ad attack: director= must be a module returning logits or a distribution")
        _hold(self, "director", director)

    def target(self, obs, ctx):
        shape = ctx.agent_shape(obs)
        if shape.numel() == 0:
            return torch.zeros(shape, dtype=torch.long, device=obs.device)
        with torch.no_grad():
            logits = _logits(self.director, obs, ctx, None, "pa_ad director")
            probs = torch.softmax(logits.reshape(-1, logits.shape[-1]), -1)
            draw = torch.multinomial(probs, 1, generator=ctx.generator)
        return draw.reshape(shape)
