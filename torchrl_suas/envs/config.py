"""Typed, validated scenario configuration: every constant of the paper's Sections II and IV-A."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

from torchrl_suas.envs.routes import RouteNetwork, paper_network


#: Upper bound of ``detection_radius``: the env parks absent aircraft slots 10x farther away than this.
MAX_DETECTION_RADIUS = 1.0e5


def _require(cond: bool, name: str, allowed: str, value) -> None:
    if not cond:
        raise ValueError(f"ScenarioConfig.{name}: must be {allowed}, got {value!r}")


@dataclass
class ScenarioConfig:
    """Scenario constants. Defaults are the paper's (Section IV-A) unless marked *ours*.

    Traffic
        n_slots: aircraft slots N per airspace (*ours*; large enough that spawns are almost never
            deferred at the default density, see ``episode/deferrals``).
        arrival_rate: Poisson arrival rate per route, aircraft per second (*ours*, tuned so the
            no-control baseline is high-density, 5-20 NMACs per episode). A float, or one per route.
        min_headway: minimum time between two arrivals on one route, s (paper: 30 s).
        horizon: episode length in steps (*ours*); the root ``truncated`` is set at the horizon.
    Aircraft (Amazon MK30)
        cruise_speed 20 m/s, speed_min 7.5 m/s, speed_max 36 m/s, speed_delta 2.57 m/s (the action).
        altitude_ft: flight level used for labels and BlueSky export only (*ours*).
    Dynamics (``eq:single_dynamics``)
        dt 1 s; wind_east, wind_north: constant wind in m/s (default calm); wind_random_max: if > 0,
        each episode adds a wind of uniform direction and speed uniform in [0, wind_random_max].
    Observation and reward (``eq:reward``)
        max_intruders m = 5, detection_radius d_r = 500 m, nmac_radius d_pz = 100 m,
        alpha = 0.1, beta = 2e-4, c_nmac = 1, lambda_u = 0.001.
        lambda_delay: weight of the delay term (*ours*, not in ``eq:reward``; default 0, the paper's
            reward): :func:`~torchrl_suas.envs.reward.delay_penalty` adds
            ``-lambda_delay * dt * max(0, 1 - v / cruise_speed)`` per aircraft and step.
    """

    # traffic
    n_slots: int = 32
    arrival_rate: float | tuple[float, ...] = 1.0 / 45.0
    min_headway: float = 30.0
    horizon: int = 1000
    # aircraft
    cruise_speed: float = 20.0
    speed_min: float = 7.5
    speed_max: float = 36.0
    speed_delta: float = 2.57
    altitude_ft: float = 300.0
    # dynamics
    dt: float = 1.0
    wind_east: float = 0.0
    wind_north: float = 0.0
    wind_random_max: float = 0.0
    # observation / reward
    max_intruders: int = 5
    detection_radius: float = 500.0
    nmac_radius: float = 100.0
    alpha: float = 0.1
    beta: float = 2e-4
    c_nmac: float = 1.0
    lambda_u: float = 0.001
    lambda_delay: float = 0.0
    network: RouteNetwork = field(default_factory=paper_network)

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            numeric = isinstance(f.default, (int, float)) and not isinstance(f.default, bool)
            if numeric and not (isinstance(value, tuple) and f.name == "arrival_rate") \
                    and (isinstance(value, bool) or not isinstance(value, (int, float))):
                raise ValueError(f"ScenarioConfig.{f.name}: must be a number, got {value!r}")
            if isinstance(value, float) and not math.isfinite(value):
                raise ValueError(f"ScenarioConfig.{f.name}: must be finite, got {value!r}")
        _require(isinstance(self.network, RouteNetwork), "network", "a RouteNetwork", self.network)
        self._validate_traffic()
        self._validate_aircraft()
        self._validate_reward()

    def _validate_traffic(self):
        _require(_is_int(self.n_slots) and self.n_slots >= 2, "n_slots", "an int >= 2", self.n_slots)
        _require(_is_int(self.horizon) and self.horizon >= 1, "horizon", "an int >= 1", self.horizon)
        _require(self.min_headway >= 0, "min_headway", ">= 0 s", self.min_headway)
        _require(self.dt > 0, "dt", "> 0 s", self.dt)
        rates = self.arrival_rates
        _require(len(rates) == self.network.n_routes, "arrival_rate",
                 f"a float or a tuple of {self.network.n_routes} floats (one per route)", self.arrival_rate)
        for rate in rates:
            _require(rate >= 0, "arrival_rate", ">= 0 aircraft/s", self.arrival_rate)
            _require(rate * self.min_headway <= 1.0, "arrival_rate",
                     f"<= 1/min_headway = {1.0 / max(self.min_headway, 1e-12):.4g} aircraft/s "
                     "(a mean inter-arrival time shorter than the minimum headway is impossible)",
                     self.arrival_rate)

    def _validate_aircraft(self):
        _require(self.speed_min > 0, "speed_min", "> 0 m/s", self.speed_min)
        _require(self.speed_min <= self.speed_max, "speed_min", f"<= speed_max = {self.speed_max}", self.speed_min)
        _require(self.speed_min <= self.cruise_speed <= self.speed_max, "cruise_speed",
                 f"in [speed_min, speed_max] = [{self.speed_min}, {self.speed_max}] m/s", self.cruise_speed)
        _require(self.speed_delta > 0, "speed_delta", "> 0 m/s", self.speed_delta)
        wind = math.hypot(self.wind_east, self.wind_north) + self.wind_random_max
        _require(self.wind_random_max >= 0, "wind_random_max", ">= 0 m/s", self.wind_random_max)
        _require(wind < self.speed_min, "wind_random_max",
                 f"such that |wind| + wind_random_max < speed_min = {self.speed_min} m/s "
                 "(an aircraft must be able to hold its track)", wind)

    def _validate_reward(self):
        _require(_is_int(self.max_intruders) and self.max_intruders >= 1, "max_intruders",
                 "an int >= 1", self.max_intruders)
        _require(self.max_intruders < self.n_slots, "max_intruders", f"< n_slots = {self.n_slots}",
                 self.max_intruders)
        _require(self.nmac_radius > 0, "nmac_radius", "> 0 m", self.nmac_radius)
        _require(self.nmac_radius <= self.detection_radius <= MAX_DETECTION_RADIUS, "detection_radius",
                 f"in [nmac_radius = {self.nmac_radius} m, {MAX_DETECTION_RADIUS:.0f} m]", self.detection_radius)
        for name in ("alpha", "beta", "c_nmac", "lambda_u", "lambda_delay"):
            _require(getattr(self, name) >= 0, name, ">= 0", getattr(self, name))
        reach = self.dt * (self.speed_max + math.hypot(self.wind_east, self.wind_north) + self.wind_random_max)
        _require(reach <= self.nmac_radius, "dt",
                 f"<= nmac_radius / (speed_max + wind) = {self.nmac_radius / (reach / self.dt):.3g} s (one step must "
                 "not carry an aircraft across the NMAC disc unseen)", self.dt)

    @property
    def arrival_rates(self) -> tuple[float, ...]:
        if isinstance(self.arrival_rate, (int, float)):
            return (float(self.arrival_rate),) * self.network.n_routes
        return tuple(float(r) for r in self.arrival_rate)

    @property
    def n_features(self) -> int:
        """Columns of one row of S: [x, y, psi, v, d_g, u_-] (Section II-A, n = 6)."""
        return 6

    def to_dict(self) -> dict:
        out = asdict(self)
        out["network"] = {
            "anchor_latlon": list(self.network.anchor_latlon),
            "routes": [
                {"name": r.name, "waypoints": [list(p) for p in r.waypoints], "labels": list(r.labels)}
                for r in self.network.routes
            ],
        }
        return out


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)
