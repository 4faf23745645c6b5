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

from torchrl_suas.training.loop import TrainContext, TrainHook
from torchrl_suas.transforms.attacks import make_attack

__all__ = ["LEARNER_TARGETS", "LearnerAdversaryHook"]

#: ``attack_target`` -> the learner's network: its :class:`~torchrl_suas.models.SUASActorCritic`
#: attribute, which is also the keyword of :func:`~torchrl_suas.transforms.attacks.make_attack` taking it.
LEARNER_TARGETS = {"policy_critic": "critic", "policy_actor": "policy"}


class LearnerAdversaryHook(TrainHook):
    """Points the transform's ``cfg.attack`` at the trained critic or actor of ``ctx.ac`` (by reference).

    The attack holds the network itself, not a copy, so every collection differentiates the current
    weights. Input gradients only: no parameter's ``.grad`` is touched
    (:func:`~torchrl_suas.transforms.attacks.gradient.objective_and_grad`).

    Args:
        target: ``policy_critic`` or ``policy_actor`` (a key of :data:`LEARNER_TARGETS`).
    """

    name = "adversary"

    def __init__(self, target: str):
        if target not in LEARNER_TARGETS:
            raise ValueError(f"LearnerAdversaryHook: target must be one of {sorted(LEARNER_TARGETS)}, got {target!r}")
        self.network = LEARNER_TARGETS[target]

    def on_iteration_start(self, ctx: TrainContext) -> None:
        transform, network = ctx.env.transform, getattr(ctx.ac, self.network)
        if getattr(transform.attack, self.network, None) is not network:
            transform.attack = make_attack(ctx.cfg.attack, **{self.network: network})
