"""Random-noise attacks in the box of ``eq:uncertainty_set``: :class:`UniformAttack`, :class:`GaussianAttack`,
:class:`RandomSignAttack`.

All draw from the transform's generator (``ctx.generator``) and need no model.
"""

from __future__ import annotations

import torch

from torchrl_suas.transforms.attacks.base import Attack, _rand, _randn, project, uniform_in_box

__all__ = ["UniformAttack", "GaussianAttack", "RandomSignAttack"]


# --------------------------------------------------------------------------- random attacks
class UniformAttack(Attack):
    """Random noise uniform in the box: ``Xi = S + kappa * U(-1, 1)``."""

    name = "uniform"

    def forward(self, obs, kappa, ctx):
        return uniform_in_box(obs, kappa, ctx.generator)


class GaussianAttack(Attack):
    """Gaussian noise clipped to the box: ``Xi = Proj_Omega(S + sigma * kappa * N(0, 1))``.

    Args:
        sigma: standard deviation as a multiple of kappa (default 0.5).
    """

    name = "gaussian"

    def __init__(self, sigma: float = 0.5):
        super().__init__()
        if not float(sigma) >= 0:
            raise ValueError(f"sigma: must be >= 0 (a multiple of kappa), got {sigma!r}")
        self.sigma = float(sigma)

    def forward(self, obs, kappa, ctx):
        return project(obs + self.sigma * kappa * _randn(obs.shape, obs, ctx.generator), obs, kappa)

    def extra_repr(self) -> str:
        return f"sigma={self.sigma}"


class RandomSignAttack(Attack):
    """A random vertex of the box: ``Xi = S + kappa * s``, each entry of ``s`` -1 or +1 with probability 1/2.

    The gradient-free control of ``first_order`` (``eq:first_order_adversarial_state``), which moves
    every entry by the same ``kappa`` in the direction ``-sign(grad_S V(S))``: what ``first_order``
    does beyond this attack is what the critic's gradient adds. Entries with ``kappa == 0`` stay ``S``.
    """

    name = "random_sign"

    def forward(self, obs, kappa, ctx):
        sign = torch.where(_rand(obs.shape, obs, ctx.generator) < 0.5, -1.0, 1.0).to(obs.dtype)
        return project(obs + kappa * sign, obs, kappa)
