"""Statistics, tables and figures of evaluation episodes (cross-seed, rliable-based).

:mod:`.stats` (bootstrap CIs, P(improvement), the strongest attack), :mod:`.tables` (per-cell
summaries, combined seeds, CSV / Markdown tables), :mod:`.figures` (Figs. 1, 3, 5) and
:mod:`.claims` (the paper's claims next to ours). Nothing here runs an environment.
"""

from torchrl_suas.analysis.stats import interval_estimates, probability_of_improvement, strongest

__all__ = ["interval_estimates", "probability_of_improvement", "strongest"]
