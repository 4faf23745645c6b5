"""Whose critic the phase-2 training adversary differentiates (``attack_target``).

- ``teacher`` (Algorithm 1, the paper): ``Xi = S - kappa * sign(grad_S V_teacher(S))`` with the
  frozen phase-1 critic throughout (``eq:nominal_teacher_adv_state``);
- ``policy_critic`` (ours): the same attack on the critic being trained, ``V_phi``, read live, so
  the adversary follows the policy as it learns (the adaptive adversary of SA-PPO and ATLA). It is
  the evaluation suite's white-box entry ``first_order@policy_critic``
  (:mod:`torchrl_suas.evaluation.suite`), which does the most harm to the warm-start policies at
  R = 0.95 (``docs/report-tuned.md``).

:class:`PolicyCriticAdversaryHook` installs the live attack on the collector's transform before the
first collection; the teacher still supplies ``pi_theta_bar`` for the anchor term and, with
``warm_start``, the initial weights.
"""

from __future__ import annotations

from torchrl_suas.training.loop import TrainContext, TrainHook
from torchrl_suas.transforms.attacks import make_attack

__all__ = ["PolicyCriticAdversaryHook"]


class PolicyCriticAdversaryHook(TrainHook):
    """Points the transform's ``cfg.attack`` at the trained critic ``ctx.ac.critic`` (by reference).

    The attack holds the critic itself, not a copy, so every collection differentiates the current
    ``phi``. Input gradients only: no parameter's ``.grad`` is touched
    (:func:`~torchrl_suas.transforms.attacks.gradient.objective_and_grad`).
    """

    name = "adversary"

    def on_iteration_start(self, ctx: TrainContext) -> None:
        transform = ctx.env.transform
        if getattr(transform.attack, "critic", None) is not ctx.ac.critic:
            transform.attack = make_attack(ctx.cfg.attack, critic=ctx.ac.critic)
