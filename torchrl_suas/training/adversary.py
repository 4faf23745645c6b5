"""Whose network the phase-2 training adversary differentiates (``attack_target``, ``attack_mix``).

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
  (Zhang et al., 2020) in place of the paper's teacher direction;
- ``attack=mixed`` (ours) with ``attack_mix``: a mixed-strategy adversary over several suite
  entries, one drawn per agent and step (:class:`~torchrl_suas.transforms.MixedAttack`). A policy
  trained against any one of the attacks above stays weak against another; the mixture over the
  ``strongest`` suite trains against all of them at once.

:class:`LearnerAdversaryHook` installs the live attack on the collector's transform before every
collection; the teacher still supplies ``pi_theta_bar`` for the anchor term and, with
``warm_start``, the initial weights.
"""

from __future__ import annotations

from typing import Sequence

from torchrl_suas.evaluation.suite import AttackSpec
from torchrl_suas.models import SUASActorCritic
from torchrl_suas.training.builders import training_attack
from torchrl_suas.training.loop import TrainContext, TrainHook

__all__ = ["LearnerAdversaryHook"]


class LearnerAdversaryHook(TrainHook):
    """Points the transform's attack at the trained critic or actor of ``ctx.ac`` (by reference).

    Before every collection the adversary is rebuilt by
    :func:`~torchrl_suas.training.builders.training_attack` with the learner, so white-box entries
    are built as the evaluation suite builds them. Each holds the network itself, not a copy, so
    every collection differentiates the current weights. Input gradients only: no parameter's
    ``.grad`` is touched (:func:`~torchrl_suas.transforms.attacks.gradient.objective_and_grad`).

    Args:
        specs: the adversary's entries (:meth:`RobustConfig.adversary
            <torchrl_suas.training.RobustConfig.adversary>`), at least one white-box
            (``first_order@policy_critic``, ``pgd@policy_critic`` or ``policy_kl@policy_actor``).
        teacher: the frozen teacher, for the entries that target it.
        compact: :func:`~torchrl_suas.training.builders.training_attack`'s ``compact``.
    """

    name = "adversary"

    def __init__(self, specs: Sequence[AttackSpec], teacher: SUASActorCritic, *, compact: bool = False):
        self.specs = tuple(specs)
        if not any(spec.white_box for spec in self.specs):
            labels = ", ".join(spec.label for spec in self.specs)
            raise ValueError(f"LearnerAdversaryHook: none of {labels} differentiates the learner")
        self.teacher, self.compact = teacher, bool(compact)

    def on_iteration_start(self, ctx: TrainContext) -> None:
        ctx.env.transform.attack = training_attack(self.specs, self.teacher, learner=ctx.ac, compact=self.compact)
