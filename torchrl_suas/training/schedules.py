"""Schedules of loss coefficients over the training budget.

``entropy_schedule`` (a ``TrainConfig`` key): ``constant`` keeps ``c_H`` (the paper's PPO setting,
Section IV-A); ``linear`` anneals it linearly from ``c_H`` at the start to 0 when the budget of
agent-transitions is spent. The value is a function of the run's counters only, so a resumed run
uses exactly the same coefficients.
"""

from __future__ import annotations

__all__ = ["ENTROPY_SCHEDULES", "entropy_coeff_at"]

ENTROPY_SCHEDULES = ("constant", "linear")


def entropy_coeff_at(schedule: str, coeff: float, agent_transitions: int, total_agent_transitions: int) -> float:
    """``c_H`` for the iteration that starts after ``agent_transitions`` of ``total_agent_transitions``.

    Examples:
        >>> entropy_coeff_at("constant", 0.1, 500, 1000)
        0.1
        >>> entropy_coeff_at("linear", 0.5, 250, 1000)
        0.375
    """
    if schedule == "constant":
        return float(coeff)
    if schedule == "linear":
        progress = min(max(agent_transitions / total_agent_transitions, 0.0), 1.0)
        return float(coeff) * (1.0 - progress)
    raise ValueError(f"entropy_schedule must be one of {ENTROPY_SCHEDULES}, got {schedule!r}")
