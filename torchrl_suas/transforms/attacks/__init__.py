"""Pluggable GPS attacks: each maps the true observation ``S`` to ``Xi`` in ``Omega(S)``.

Every attack respects the box of ``eq:uncertainty_set``, ``|Xi - S| <= kappa`` entrywise, on the
``kappa`` it is given; :class:`~torchrl_suas.transforms.GPSSpoofTransform` passes a kappa that is 0
on padded aircraft slots and absent intruder rows (given its mask keys, as
:func:`~torchrl_suas.transforms.airspace_spoof_transform` does), so those entries are never changed.

========================  ==================================================================
name                      attack
========================  ==================================================================
``first_order``           the paper: ``Xi = S - kappa * sign(grad V(S))``
                          (``eq:first_order_adversarial_state`` / ``eq:nominal_teacher_adv_state``)
``pgd``                   k-step projected sign-gradient descent on the critic, random start
``policy_kl``             white-box PGD maximising ``KL(pi(.|S) || pi(.|Xi))`` (MAD, SA-PPO eval)
``uniform``, ``gaussian``  random noise clipped to the box
``random_sign``           a random vertex of the box (the gradient-free control of ``first_order``)
``drag_off``              persistent spoofing walking the position away (Limitation 1)
``shared_source``         one spoofer shifting every aircraft within its radius (correlated)
``pa_ad``                 the learned adversary: a trained director picks the action to induce,
                          a targeted PGD on the actor realises it (PA-AD)
========================  ==================================================================

:class:`MixedAttack` mixes attacks: each agent's ``Xi`` comes from a component drawn per agent and step.
It is built from its components, so it is not in the registry; nor is
:class:`TargetedPolicyAttack`, whose target action comes from the tensordict (the ``adversary``
recipe's env, :class:`~torchrl_suas.transforms.VictimTransform`). :func:`gather_agents` gives the
context of a subset of the agents, so that an attack runs on those agents only (the mixture and
the transform compact this way).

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

from torchrl_suas.transforms.attacks.base import (
    ATTACKS,
    Attack,
    AttackContext,
    first_order_xi,
    gather_agents,
    make_attack,
    project,
    register_attack,
    uniform_in_box,
)
from torchrl_suas.transforms.attacks.gradient import FirstOrderAttack, PGDAttack, PolicyKLAttack
from torchrl_suas.transforms.attacks.mixture import MixedAttack
from torchrl_suas.transforms.attacks.noise import GaussianAttack, RandomSignAttack, UniformAttack
from torchrl_suas.transforms.attacks.persistent import DragOffAttack, SharedSourceAttack
from torchrl_suas.transforms.attacks.targeted import DirectorAttack, TargetedPolicyAttack

__all__ = [
    "AttackContext",
    "Attack",
    "FirstOrderAttack",
    "PGDAttack",
    "PolicyKLAttack",
    "UniformAttack",
    "GaussianAttack",
    "RandomSignAttack",
    "DragOffAttack",
    "SharedSourceAttack",
    "TargetedPolicyAttack",
    "DirectorAttack",
    "MixedAttack",
    "ATTACKS",
    "make_attack",
    "register_attack",
    "project",
    "first_order_xi",
    "uniform_in_box",
    "gather_agents",
]

# the built-in attacks, in the registry under their names (on import of torchrl_suas.transforms)
for _cls in (FirstOrderAttack, PGDAttack, PolicyKLAttack, UniformAttack, GaussianAttack, RandomSignAttack,
             DragOffAttack, SharedSourceAttack, DirectorAttack):
    register_attack(_cls)
