"""Schedules of the entropy coefficient and the learning rate over the training budget.

Two ``TrainConfig`` keys take a schedule:

- ``entropy_schedule`` for ``c_H`` (``entropy_coeff``);
- ``lr_schedule`` for Adam's learning rate (``lr``), set on every parameter group before each
  iteration's update (*ours*; the paper keeps it constant, Section IV-A).

``constant`` keeps the configured value (the paper's PPO setting); ``linear`` anneals it linearly
from the configured value at the start to 0 when the budget of agent-transitions is spent (the
learning-rate annealing of common PPO implementations, e.g. CleanRL's ``anneal_lr``). The value is
a function of the run's counters only, so a resumed run uses exactly the same values.
"""

from __future__ import annotations

__all__ = ["SCHEDULES", "scheduled_value"]

SCHEDULES = ("constant", "linear")


def scheduled_value(schedule: str, start: float, agent_transitions: int, total_agent_transitions: int) -> float:
    """The value of a schedule for the iteration that starts after ``agent_transitions`` of
    ``total_agent_transitions``.

    Args:
        schedule: one of :data:`SCHEDULES`.
        start: the configured value (``entropy_coeff`` or ``lr``).
        agent_transitions: agent-transitions collected before this iteration.
        total_agent_transitions: the run's budget.

    Examples:
        >>> scheduled_value("constant", 0.1, 500, 1000)
        0.1
        >>> scheduled_value("linear", 0.5, 250, 1000)
        0.375
    """
    if schedule == "constant":
        return float(start)
    if schedule == "linear":
        progress = min(max(agent_transitions / total_agent_transitions, 0.0), 1.0)
        return float(start) * (1.0 - progress)
    raise ValueError(f"schedule must be one of {SCHEDULES}, got {schedule!r}")
