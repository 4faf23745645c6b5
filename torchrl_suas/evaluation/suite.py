"""The attack suite of an evaluation: which attacks, differentiating whom.

An entry is ``name@target`` (``name`` alone for the attacks that differentiate nothing):

==========================  ===================================================================
entry                       attack
==========================  ===================================================================
``first_order@teacher``     the paper's protocol: ``Xi = S - kappa sign(grad V_teacher(S))``, the
                            nominal teacher's critic for every evaluated policy (a *transfer*
                            attack against any policy but the teacher itself)
``first_order@policy_critic``  the same closed form from the evaluated policy's own critic (white box)
``pgd@policy_critic``       10-step projected sign-gradient descent on the policy's own critic
``pgd@teacher``             the same on the teacher's critic
``policy_kl@policy_actor``  10-step PGD maximising ``KL(pi(.|S) || pi(.|Xi))`` of the evaluated actor
                            (the MAD attack of SA-PPO's evaluation)
``policy_kl@teacher``       the same on the teacher's actor (transfer)
``pa_ad@adversary``         the learned adversary: a director trained against the evaluated policy
                            (the ``adversary`` recipe; ``evaluate adversaries=[...]``, one per policy)
                            picks the action to induce, a 5-step targeted PGD on the actor realises it
``uniform``, ``gaussian``,  random and persistent attacks of :mod:`torchrl_suas.transforms.attacks`
``random_sign``, ``drag_off``,  (``random_sign``: a random vertex of the box, the gradient-free control of
``shared_source``           ``first_order``; ``drag_off``'s R is a per-step capture probability, each
                            capture lasting 60 steps, so at R >= 0.15 it corrupts about 90% of the steps)
==========================  ===================================================================

Every entry uses the same ``kappa`` box (:func:`~torchrl_suas.transforms.airspace_kappa`), so the
entries differ only in how they choose ``Xi`` inside it. :data:`SUITES` names whole suites:
``strongest`` is the robust-RL literature's protocol (SA-PPO, ATLA, WocaR): report, per policy and R,
the entry that does the most harm.
"""

from __future__ import annotations

from dataclasses import dataclass

from torchrl_suas.transforms.attacks import ATTACKS, make_attack

__all__ = ["AttackSpec", "SUITES", "TARGETS", "parse_suite"]

#: Whose network an attack differentiates, per attack name (an empty tuple: none).
TARGETS: dict[str, tuple[str, ...]] = {
    "first_order": ("teacher", "policy_critic"),
    "pgd": ("teacher", "policy_critic"),
    "policy_kl": ("policy_actor", "teacher"),
    "pa_ad": ("adversary",),
}

#: Named suites (``attacks=<name>``).
SUITES: dict[str, tuple[str, ...]] = {
    "paper": ("first_order@teacher",),
    "strongest": ("first_order@teacher", "first_order@policy_critic", "pgd@policy_critic", "policy_kl@policy_actor"),
}


@dataclass(frozen=True)
class AttackSpec:
    """One suite entry: attack ``name`` (a registry name) against ``target`` (``None``: no network)."""

    name: str
    target: str | None = None

    @property
    def label(self) -> str:
        return f"{self.name}@{self.target}" if self.target else self.name

    @property
    def white_box(self) -> bool:
        """Whether the attack differentiates the evaluated policy's own networks."""
        return self.target in ("policy_critic", "policy_actor")

    @property
    def learned(self) -> bool:
        """Whether the entry needs a director trained against each evaluated policy (``pa_ad``)."""
        return self.target == "adversary"

    def build(self, model=None, teacher=None, director=None):
        """``(teacher critic for GPSSpoofTransform or None, Attack)`` for one evaluated policy.

        Args:
            model: the evaluated :class:`~torchrl_suas.models.SUASActorCritic` (``None`` for a
                baseline, which only white-box entries need).
            teacher: the nominal teacher's :class:`~torchrl_suas.models.SUASActorCritic` (for the
                ``teacher`` target).
            director: the learned adversary's :class:`~torchrl_suas.models.SUASActorCritic`, trained
                against ``model`` (for the ``adversary`` target).
        """
        source = teacher if self.target == "teacher" else model
        if self.target is not None and source is None:
            whose = "the teacher checkpoint (teacher=...)" if self.target == "teacher" else "a trained policy"
            raise ValueError(f"attack {self.label}: needs {whose}")
        if self.learned:
            if director is None:
                raise ValueError(f"attack {self.label}: needs the policy's learned adversary (adversaries=...)")
            return None, make_attack("pa_ad", director=director.policy, policy=model.policy)
        if self.name == "policy_kl":
            return None, make_attack("policy_kl", policy=source.policy)
        if self.target == "teacher":
            return source.critic, make_attack(self.name)  # the transform freezes a copy of V_teacher
        if self.target == "policy_critic":
            return None, make_attack(self.name, critic=source.critic)
        return None, make_attack(self.name)


def parse_suite(entries) -> list[AttackSpec]:
    """The :class:`AttackSpec` of every entry of ``entries`` (a suite name, or a list of entries).

    Raises:
        ValueError: an unknown suite, attack or target, or a duplicate entry; the message names it.
    """
    if isinstance(entries, str):
        if entries in SUITES:
            entries = SUITES[entries]
        elif "@" in entries or entries in ATTACKS:
            entries = [entries]
        else:
            raise ValueError(f"unknown suite {entries!r}; suites: {sorted(SUITES)}, or a list of name@target entries")
    specs = []
    for entry in entries:
        name, _, target = str(entry).partition("@")
        if name not in ATTACKS:
            raise ValueError(f"{entry!r}: unknown attack {name!r}; known: {sorted(ATTACKS)}")
        targets = TARGETS.get(name, ())
        if targets and target not in targets:
            raise ValueError(f"{entry!r}: attack {name} needs a target, one of {list(targets)} (e.g. {name}@{targets[0]})")
        if not targets and target:
            raise ValueError(f"{entry!r}: attack {name} differentiates no network; write it without '@{target}'")
        specs.append(AttackSpec(name, target or None))
    labels = [s.label for s in specs]
    duplicate = next((x for x in labels if labels.count(x) > 1), None)
    if duplicate:
        raise ValueError(f"{duplicate!r} appears twice")
    if not specs:
        raise ValueError("an empty suite")
    return specs


def legacy_entry(attack: str, attack_target: str) -> str:
    """The suite entry of the single-attack keys ``attack`` / ``attack_target``.

    ``policy_kl`` always attacked the evaluated policy's actor, whatever ``attack_target`` said.
    """
    if attack == "policy_kl":
        return "policy_kl@policy_actor"
    return f"{attack}@{attack_target}" if attack in TARGETS else attack
