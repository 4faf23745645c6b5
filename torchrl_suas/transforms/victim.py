"""The learned adversary's MDP: the airspace with a fixed victim policy inside it (:class:`VictimTransform`).

The adversary (PA-AD's *director*) observes the true state ``S`` and acts with a target action
``a*`` per aircraft. Before every step the transform's inverse

1. R-contaminates the victim's observation with :class:`~torchrl_suas.transforms.GPSSpoofTransform`
   and :class:`~torchrl_suas.transforms.attacks.TargetedPolicyAttack` towards ``a*``
   (``Xi = argmax log pi_victim(a* | Xi)`` over ``Omega(S)``, ``eq:uncertainty_set``);
2. lets the victim act on what it observes (greedy or sampled);
3. hands the victim's action to the airspace.

The collected data keep the director's ``a*`` (the action the adversary's PPO learns from); the
airspace flies the victim's. On the step the reward becomes the adversary's: minus the separation
part of ``eq:reward`` on the true next state, ``-sum_j q(d_oj(S_{t+1}))``. The victim's control
penalty ``g(u_t)`` is taken out, so the adversary earns only from losses of separation and NMACs.
"""

from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs import Transform
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_suas.envs.airspace import speed_command
from torchrl_suas.envs.config import ScenarioConfig
from torchrl_suas.envs.keys import ACTION_KEY, AGENTS, INTRUDER_MASK_KEY, MASK_KEY, OBS_KEY, REWARD_KEY
from torchrl_suas.envs.reward import control_penalty
from torchrl_suas.transforms.airspace import airspace_spoof_transform
from torchrl_suas.transforms.attacks import TargetedPolicyAttack
from torchrl_suas.transforms.kappa import KAPPA_DG

__all__ = ["VICTIM_MODES", "VictimTransform"]

VICTIM_MODES = ("greedy", "sampled")


class VictimTransform(Transform):
    """Puts a frozen victim policy in the airspace; the env's actor becomes the adversary.

    Args:
        victim: the victim's actor (a ``ProbabilisticActor`` on the airspace's keys, e.g.
            ``SUASActorCritic.policy``), held by reference and run without gradients to its weights.
        scenario: the airspace's :class:`~torchrl_suas.envs.ScenarioConfig` (for ``g(u)``);
            ``lambda_delay`` must be 0 (the reward is then ``eq:reward``'s separation and control parts).
        corruption_prob: R of ``eq:r_contam``: the chance that an aircraft's victim observes ``Xi`` at a step.
        victim_mode: ``greedy`` (the victim's argmax) or ``sampled``.
        kappa_dg: the along-route distance bound of :func:`~torchrl_suas.transforms.airspace_kappa`.
        steps, step_size: :class:`~torchrl_suas.transforms.attacks.TargetedPolicyAttack`'s.
        seed: seed of the corruption draws (:meth:`set_seed` reseeds them).

    Examples:
        >>> from torchrl.envs import TransformedEnv
        >>> from torchrl_suas.envs import AirspaceEnv
        >>> from torchrl_suas.models import make_actor_critic
        >>> base = AirspaceEnv(batch_size=[2], seed=0)
        >>> victim = make_actor_critic(base)  # stands for a trained policy
        >>> env = TransformedEnv(base, VictimTransform(victim.policy, base.config, seed=0))
        >>> data = env.rollout(3)  # random directors' targets; the victim flies
        >>> bool((data["next", "agents", "reward"] >= 0).all())  # minus the separation penalty
        True
    """

    def __init__(self, victim, scenario: ScenarioConfig, *, corruption_prob: float = 1.0,
                 victim_mode: str = "sampled", kappa_dg: float = KAPPA_DG, steps: int = 5,
                 step_size: float | None = None, seed: int | None = None):
        super().__init__()
        if victim_mode not in VICTIM_MODES:
            raise ValueError(f"victim_mode: one of {VICTIM_MODES}, got {victim_mode!r}")
        if scenario.lambda_delay != 0:
            raise ValueError("VictimTransform: the scenario's lambda_delay must be 0 (the adversary's reward is "
                             f"eq:reward's separation part), got {scenario.lambda_delay}")
        object.__setattr__(self, "victim", victim)  # by reference, as a white-box attack target
        self.scenario, self.victim_mode = scenario, victim_mode
        attack = TargetedPolicyAttack(victim, target_key=ACTION_KEY, steps=steps, step_size=step_size)
        self.spoof = airspace_spoof_transform(None, kappa_dg=kappa_dg, corruption_prob=corruption_prob,
                                              attack=attack, seed=seed, adv_for_all=False)

    def set_seed(self, seed: int) -> None:
        """Reseed the corruption draws."""
        self.spoof.set_seed(seed)

    @property
    def corruption_prob(self) -> torch.Tensor:
        return self.spoof.corruption_prob

    @corruption_prob.setter
    def corruption_prob(self, value) -> None:
        self.spoof.corruption_prob = value

    def victim_view(self, tensordict: TensorDictBase) -> TensorDictBase:
        """The airspace group as the victim sees it: observation R-contaminated towards ``a*``
        (``tensordict[ACTION_KEY]``), the corruption flag, and the victim's action on it."""
        view = tensordict.select(OBS_KEY, INTRUDER_MASK_KEY, MASK_KEY, ACTION_KEY)
        view = self.spoof.forward(view)
        exploration = ExplorationType.DETERMINISTIC if self.victim_mode == "greedy" else ExplorationType.RANDOM
        with torch.no_grad(), set_exploration_type(exploration):
            acted = self.victim(view.select(*self.victim.in_keys).copy())
        view.set(ACTION_KEY, acted.get(ACTION_KEY))
        return view

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Replace the director's ``a*`` by the victim's action (on copies: the collected data keep ``a*``)."""
        view = self.victim_view(tensordict)
        tensordict.set(AGENTS, tensordict.get(AGENTS).clone(False))  # inv's clone is shallow
        tensordict.set(ACTION_KEY, view.get(ACTION_KEY))
        return tensordict

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        """The adversary's reward: ``-(r - g(u))`` = minus the separation part of ``eq:reward``."""
        action = tensordict.get(ACTION_KEY)  # the victim's (after _inv_call)
        acted = tensordict.get(MASK_KEY)
        command = speed_command(action, acted, self.scenario)
        g = torch.where(acted, control_penalty(command, self.scenario), torch.zeros_like(command))
        next_tensordict.set(REWARD_KEY, -(next_tensordict.get(REWARD_KEY) - g.unsqueeze(-1)))
        return next_tensordict
