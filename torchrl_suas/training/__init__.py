"""The training framework's library parts (the PPO loop itself is :mod:`torchrl_suas.recipes.train`).

- :mod:`~torchrl_suas.training.diagnostics`: per-iteration decisiveness and per-term gradient norms.
- :mod:`~torchrl_suas.training.schedules`: coefficient schedules over the training budget.
"""

from torchrl_suas.training.diagnostics import ACTION_NAMES, policy_statistics, term_gradient_norms
from torchrl_suas.training.schedules import ENTROPY_SCHEDULES, entropy_coeff_at

__all__ = ["ACTION_NAMES", "ENTROPY_SCHEDULES", "entropy_coeff_at", "policy_statistics", "term_gradient_norms"]
