"""Statistics, tables and figures of evaluation episodes (cross-seed, rliable-based)."""

from torchrl_suas.analysis.stats import interval_estimates, probability_of_improvement, strongest

__all__ = ["interval_estimates", "probability_of_improvement", "strongest"]
