"""Random-noise attacks in the box of ``eq:uncertainty_set``: :class:`UniformAttack`, :class:`GaussianAttack`.

Both draw from the transform's generator (``ctx.generator``) and need no model.
"""

from __future__ import annotations

from torchrl_suas.transforms.attacks.base import Attack, _randn, project, uniform_in_box

__all__ = ["UniformAttack", "GaussianAttack"]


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
