"""A mixed-strategy adversary: each agent's ``Xi`` from one of several attacks, drawn per agent and step.

:class:`MixedAttack` holds ``K`` stateless component attacks and weights ``w``. At every call it
draws, independently per agent, a component ``k ~ Categorical(w)`` from the transform's generator
and returns that component's ``Xi``. Every component respects ``Omega(S)``, so the mixture does.

By default (``compact=True``) each component runs only on the agents that drew it, gathered into one
batch (:func:`~torchrl_suas.transforms.attacks.base.gather_agents`). With ``compact=False`` every
component runs on the whole batch and a ``torch.where`` picks, at the sum of their costs. Compacting
saves what scales with the batch, not the fixed cost of each model call (``bench/mixture_cost.py``
measures both). Both settings give each agent ``Xi`` from the same distribution. Components that
draw random numbers (PGD's random start) draw fewer of them when compact, so the two settings give
different samples from the same seed.

A training adversary that mixes the evaluation suite's entries (``attack=mixed`` in the ``robust``
recipe, :mod:`torchrl_suas.training.adversary`) is the mixed strategy of a zero-sum game against
the policy: a policy trained against one attack can stay weak against another (``docs/report-tuned.md``).
"""

from __future__ import annotations

from typing import Sequence

import torch
from torch import nn

from torchrl_suas.transforms.attacks.base import Attack, AttackContext, _event_view, _rand, gather_agents

__all__ = ["MixedAttack"]


class MixedAttack(Attack):
    """``Xi`` of a component drawn per agent and step with probabilities ``weights``.

    The corruption draw is the default iid ``Bernoulli(R)`` of ``eq:r_contam``. The component draw
    comes after it, from the same generator, so the same seed gives the same ``Xi``.

    Args:
        components: the attacks to mix, at least one, none stateful (a persistent attack has its own
            state and corruption process, which a per-step draw would break).
        weights: the probability of each component (non-negative, summing to a positive number,
            normalised); default uniform.
        compact: run each component only on the agents that drew it (default) or on all of them.
            Compacting needs per-agent (decentralised) models; when the context's observation group
            is not batched over the agents, the components run on the whole batch.

    Examples:
        >>> import torch
        >>> from torchrl_suas.transforms.attacks import AttackContext, MixedAttack, make_attack
        >>> mix = MixedAttack([make_attack("uniform"), make_attack("gaussian")], weights=[3, 1])
        >>> obs, kappa = torch.zeros(8, 6), torch.full((6,), 0.5)
        >>> xi = mix(obs, kappa, AttackContext(generator=torch.Generator().manual_seed(0)))
        >>> bool(((xi - obs).abs() <= kappa).all())
        True
        >>> mix.probabilities.tolist()
        [0.75, 0.25]
    """

    name = "mixed"

    def __init__(self, components: Sequence[Attack], weights: Sequence[float] | None = None, *,
                 compact: bool = True):
        super().__init__()
        components = list(components)
        if not components or not all(isinstance(c, Attack) for c in components):
            raise ValueError(f"mixed attack: components must be a non-empty list of Attacks, got {components!r}")
        stateful = [c.name for c in components if c.stateful]
        if stateful:
            raise ValueError(f"mixed attack: component {stateful[0]!r} is stateful; mix stateless attacks")
        w = torch.ones(len(components)) if weights is None else torch.as_tensor(weights, dtype=torch.float64)
        if w.shape != (len(components),) or not torch.isfinite(w).all() or (w < 0).any() or not w.sum() > 0:
            raise ValueError(f"mixed attack: weights must be {len(components)} non-negative numbers with a positive "
                             f"sum, got {weights!r}")
        self.components = nn.ModuleList(components)
        self.compact = bool(compact)
        self.register_buffer("probabilities", (w / w.sum()).float(), persistent=False)

    @property
    def needs_grad(self) -> bool:  # type: ignore[override]
        return any(c.needs_grad for c in self.components)

    def choice(self, obs: torch.Tensor, ctx: AttackContext) -> torch.Tensor:
        """The component index of every agent, long ``[*agent_shape]`` (inverse-CDF of one uniform)."""
        u = _rand(ctx.agent_shape(obs), obs, ctx.generator)
        cdf = torch.cumsum(self.probabilities.to(obs.device, obs.dtype), 0)
        return torch.searchsorted(cdf, u.contiguous(), right=True).clamp_(max=len(self.components) - 1)

    def forward(self, obs, kappa, ctx):
        pick = self.choice(obs, ctx)
        xi, kappa_full = obs, None
        for k, component in enumerate(self.components):
            chosen = pick == k
            if not bool(chosen.any()):
                continue
            sub = gather_agents(ctx, chosen) if self.compact and not bool(chosen.all()) else None
            if sub is None:
                xi = torch.where(_event_view(chosen, ctx.event_dims), component(obs, kappa, ctx), xi)
                continue
            if kappa_full is None:
                xi, kappa_full = xi.clone(), kappa.expand_as(obs)
            xi[chosen] = component(obs[chosen], kappa_full[chosen], sub)
        return xi

    def extra_repr(self) -> str:
        return f"probabilities={[round(p, 4) for p in self.probabilities.tolist()]}, compact={self.compact}"
