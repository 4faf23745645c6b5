"""Whose network the phase-2 training adversary differentiates (``attack_target``).

- ``teacher`` (Algorithm 1, the paper): ``Xi = S - kappa * sign(grad_S V_teacher(S))`` with the
  frozen phase-1 critic throughout (``eq:nominal_teacher_adv_state``);
- ``policy_critic`` (ours): the same attack on the critic being trained, ``V_phi``, read live, so
  the adversary follows the policy as it learns (the adaptive adversary of SA-PPO and ATLA). It is
  the evaluation suite's white-box entry ``first_order@policy_critic``
  (:mod:`torchrl_suas.evaluation.suite`), which does the most harm to the warm-start policies at
  R = 0.95 (``docs/report-tuned.md``);
- ``policy_actor`` (ours, with ``attack=policy_kl``): PGD maximising
  ``KL(pi_theta(.|S) || pi_theta(.|Xi))`` over ``Omega(S)`` on the actor being trained, the suite's
  ``policy_kl@policy_actor`` (the MAD attack). ``eq:inv_kl`` then measures the KL at its own
  maximiser over the box, found at collection time: the state-adversarial regulariser of SA-PPO
  (Zhang et al., 2020) in place of the paper's teacher direction.

:class:`LearnerAdversaryHook` installs the live attack on the collector's transform before every
collection; the teacher still supplies ``pi_theta_bar`` for the anchor term and, with
``warm_start``, the initial weights.
"""

from __future__ import annotations

from torchrl_suas.evaluation.suite import AttackSpec
from torchrl_suas.training.loop import TrainContext, TrainHook

__all__ = ["LearnerAdversaryHook"]


class LearnerAdversaryHook(TrainHook):
    """Points the transform's attack at the trained critic or actor of ``ctx.ac`` (by reference).

    The attack is built by :meth:`AttackSpec.build <torchrl_suas.evaluation.AttackSpec.build>` on the
    learner, as the evaluation suite builds its white-box entries, before every collection. It holds
    the network itself, not a copy, so every collection differentiates the current weights. Input
    gradients only: no parameter's ``.grad`` is touched
    (:func:`~torchrl_suas.transforms.attacks.gradient.objective_and_grad`).

    Args:
        spec: a white-box entry, ``first_order@policy_critic``, ``pgd@policy_critic`` or
            ``policy_kl@policy_actor`` (``AttackSpec(cfg.attack, cfg.attack_target)``).
    """

    name = "adversary"

    def __init__(self, spec: AttackSpec):
        if not spec.white_box:
            raise ValueError(f"LearnerAdversaryHook: {spec.label} does not differentiate the learner")
        self.spec = spec

    def on_iteration_start(self, ctx: TrainContext) -> None:
        ctx.env.transform.attack = self.spec.build(model=ctx.ac)[1]
