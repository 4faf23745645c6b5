"""Per-episode safety metrics of the airspace, accumulated on the TRUE state, batched over envs.

All counters have shape ``[B]`` and are exposed by :class:`~torchrl_suas.envs.AirspaceEnv` under the
``"episode"`` key of every step (cumulative since the last reset), so the value at the last step of
an episode is that episode's figure.

- ``nmac_events``: pairs that *enter* d <= d_pz; one encounter counts once, however long it lasts.
- ``nmac_time``: pair-seconds spent at d <= d_pz.
- ``los_events``: pairs that enter d <= d_r (loss of separation at the detection radius).
- ``min_separation``: smallest pair distance seen in the episode (``inf`` if never two aircraft).
- ``completed_flights``, ``mean_flight_time`` (s) and ``mean_delay`` (s, flight time minus the
  no-conflict flight at cruise speed in calm air); NaN while no flight has completed.
- ``spawned`` and ``deferrals``: arrivals that found no free slot (each deferred arrival counts
  once; it spawns as soon as a slot frees).
- ``flight_hours``: aircraft-hours airborne (each aircraft counts ``dt`` for every step it flies), the
  exposure behind a rate such as NMAC events per flight hour, ``nmac_events / flight_hours``.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

METRIC_NAMES = (
    "nmac_events",
    "nmac_time",
    "los_events",
    "min_separation",
    "completed_flights",
    "mean_flight_time",
    "mean_delay",
    "spawned",
    "deferrals",
    "flight_hours",
)


class SafetyMetrics:
    """Accumulators for :data:`METRIC_NAMES`, plus the per-pair encounter state ``[B, N, N]``."""

    _COUNTERS = ("nmac_events", "nmac_time", "los_events", "completed_flights", "flight_time_sum",
                 "delay_sum", "spawned", "deferrals", "flight_hours")

    def __init__(self, batch: int, n_slots: int, device: torch.device):
        zeros = lambda: torch.zeros(batch, device=device)  # noqa: E731
        self.counters = {name: zeros() for name in self._COUNTERS}
        self.min_separation = torch.full((batch,), float("inf"), device=device)
        self.in_nmac = torch.zeros(batch, n_slots, n_slots, dtype=torch.bool, device=device)
        self.in_los = torch.zeros_like(self.in_nmac)

    def reset(self, env_mask: torch.Tensor) -> None:
        for value in self.counters.values():
            value.masked_fill_(env_mask, 0.0)
        self.min_separation.masked_fill_(env_mask, float("inf"))
        self.in_nmac.masked_fill_(env_mask[:, None, None], False)
        self.in_los.masked_fill_(env_mask[:, None, None], False)

    def update_pairs(self, distance: torch.Tensor, nmac_radius: float, detection_radius: float, dt: float,
                     ghost_distance: float = float("inf")) -> None:
        """Update encounter counters from the symmetric pair distances ``[B, N, N]`` of the true next
        state (``inf`` on the diagonal, >= ``ghost_distance`` for absent aircraft); each pair appears
        twice, hence / 2."""
        nmac = distance <= nmac_radius
        los = distance <= detection_radius
        self.counters["nmac_events"] += (nmac & ~self.in_nmac).sum((1, 2)) / 2
        self.counters["los_events"] += (los & ~self.in_los).sum((1, 2)) / 2
        self.counters["nmac_time"] += nmac.sum((1, 2)) * (dt / 2)
        self.in_nmac, self.in_los = nmac, los
        closest = distance.amin((1, 2))
        closest = closest.masked_fill(closest >= ghost_distance / 2, float("inf"))  # fewer than 2 aircraft
        torch.minimum(self.min_separation, closest, out=self.min_separation)

    def record_arrivals(self, arrived: torch.Tensor, flight_time: torch.Tensor, nominal_time: torch.Tensor):
        """``arrived [B, N]``; flight and nominal times ``[B, N]`` in seconds."""
        arrived_f = arrived.float()
        self.counters["completed_flights"] += arrived_f.sum(1)
        self.counters["flight_time_sum"] += (flight_time * arrived_f).sum(1)
        self.counters["delay_sum"] += ((flight_time - nominal_time) * arrived_f).sum(1)

    def record_airborne(self, airborne: torch.Tensor, dt: float) -> None:
        """``airborne [B, N]``: the aircraft that flew this step of ``dt`` seconds."""
        self.counters["flight_hours"] += airborne.sum(1) * (dt / 3600.0)

    def record_spawns(self, spawned: torch.Tensor, newly_deferred: torch.Tensor) -> None:
        self.counters["spawned"] += spawned.sum(1)
        self.counters["deferrals"] += newly_deferred.sum(1)

    def as_tensordict(self, batch_size) -> TensorDict:
        c = self.counters
        done = c["completed_flights"]
        nan = torch.full_like(done, float("nan"))
        safe = done.clamp_min(1.0)
        return TensorDict(
            {
                "nmac_events": c["nmac_events"].clone(),
                "nmac_time": c["nmac_time"].clone(),
                "los_events": c["los_events"].clone(),
                "min_separation": self.min_separation.clone(),
                "completed_flights": done.clone(),
                "mean_flight_time": torch.where(done > 0, c["flight_time_sum"] / safe, nan),
                "mean_delay": torch.where(done > 0, c["delay_sum"] / safe, nan),
                "spawned": c["spawned"].clone(),
                "deferrals": c["deferrals"].clone(),
                "flight_hours": c["flight_hours"].clone(),
            },
            batch_size=batch_size,
        )
