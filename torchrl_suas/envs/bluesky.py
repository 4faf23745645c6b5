"""BlueSky bridge: one episode of our scenario as a BlueSky ``.scn`` file (:func:`export_scenario`).

The traffic is drawn by :class:`~torchrl_suas.envs.AirspaceEnv` itself (no second random generator):
:func:`traffic_schedule` steps an ``AirspaceEnv(config, batch_size=[batch_size], seed=seed)`` with
the hold action for ``config.horizon`` steps and records every spawn of airspace ``episode``
(time, route, origin, heading, speed). ``evaluate`` rolls out batches the same way (one seeded
``AirspaceEnv`` of ``B`` airspaces per rollout, seed ``eval_seed + start``, airspace ``i`` is one
episode), so ``seed=eval_seed + start, episode=i, batch_size=B`` is the traffic of that row. The
env's generator draws every step's arrivals for the whole batch at once, so the traffic of airspace
``i`` depends on ``B``: give the ``batch_size`` of the rollout you want to reproduce.

Policies do not change the schedule (the arrival draws do not depend on the actions) unless an
arrival finds all slots taken and is deferred; the schedule is that of the no-control rollout and
its deferral count is returned and written in the file's header (0 for seed 0 at the default
density, 1000 steps).

BlueSky (the ``[bluesky]`` extra, ``bluesky-simulator``) is imported only by the functions that run
it (:func:`init_bluesky`), never at import time: writing and reading ``.scn`` files needs nothing.

Units: BlueSky takes lat/lon in degrees, headings in degrees clockwise from north, altitudes in ft,
speeds as calibrated airspeed in kt, radii in NM. Our speeds are true airspeeds in m/s; the ``CRE``
speed is the CAS of our TAS at ``config.altitude_ft`` in the ISA (:func:`tas_to_cas`, the formula of
``bluesky.tools.aero.vtas2cas``), so BlueSky flies our TAS.
"""

from __future__ import annotations

import math
import shlex
from dataclasses import dataclass
from pathlib import Path

import torch

from torchrl_suas.envs.config import ScenarioConfig

__all__ = ["AIRCRAFT_TYPE", "Flight", "Schedule", "export_scenario", "init_bluesky", "read_scenario",
           "scenario_lines", "tas_to_cas", "traffic_schedule"]

#: BlueSky aircraft type: the OpenAP rotorcraft "Amzn" (Amazon octocopter), speed envelope
#: -44..44 m/s, acceleration 3.5 m/s^2, so it flies the MK30's 7.5-36 m/s and a 2.57 m/s step in 1 s.
AIRCRAFT_TYPE = "AMZN"
KT = 1852.0 / 3600.0  # m/s per knot (BlueSky's aero.kts)
NM = 1852.0  # m per nautical mile
FT = 0.3048  # m per foot
#: Vertical half-height of the protected zone written as ``ZONEDH`` (ft): every aircraft flies at
#: ``config.altitude_ft``, so only the horizontal radius matters.
ZONE_DH_FT = 50.0

# ISA constants of bluesky.tools.aero
_P0, _RHO0, _T0, _GAMMA, _R, _G0, _BETA = 101325.0, 1.225, 288.15, 1.40, 287.05287, 9.80665, -0.0065


def _isa(h: float) -> tuple[float, float]:
    """ISA troposphere ``(pressure Pa, density kg/m^3)`` at altitude ``h`` m."""
    t = _T0 + _BETA * h
    p = _P0 * (t / _T0) ** (-_G0 / (_BETA * _R))
    return p, p / (_R * t)


def tas_to_cas(tas: float, alt_m: float) -> float:
    """Calibrated airspeed (m/s) of true airspeed ``tas`` (m/s) at ``alt_m`` in the ISA (compressible)."""
    p, rho = _isa(alt_m)
    qdyn = p * ((1.0 + rho * tas * tas / (7.0 * p)) ** 3.5 - 1.0)
    return math.sqrt(7.0 * _P0 / _RHO0 * ((qdyn / _P0 + 1.0) ** (2.0 / 7.0) - 1.0))


def cas_to_tas(cas: float, alt_m: float) -> float:
    """Inverse of :func:`tas_to_cas`."""
    p, rho = _isa(alt_m)
    qdyn = _P0 * ((1.0 + _RHO0 * cas * cas / (7.0 * _P0)) ** 3.5 - 1.0)
    return math.sqrt(7.0 * p / rho * ((1.0 + qdyn / p) ** (2.0 / 7.0) - 1.0))


def compass_heading(psi: float) -> float:
    """Our heading (rad, counter-clockwise from east) as BlueSky's (deg, clockwise from north)."""
    return (90.0 - math.degrees(psi)) % 360.0


@dataclass(frozen=True)
class Flight:
    """One spawn of the schedule: the aircraft appears at ``time`` s at the origin of ``route``."""

    flight_id: int
    route: int
    time: float
    x: float
    y: float
    psi: float  # rad, counter-clockwise from east (crab heading under wind)
    speed: float  # true airspeed, m/s

    @property
    def acid(self) -> str:
        return f"UAS{self.flight_id:04d}"


@dataclass(frozen=True)
class Schedule:
    """The traffic of one episode: its flights in spawn order, the airspace's wind and deferrals."""

    flights: tuple[Flight, ...]
    wind: tuple[float, float]  # east, north, m/s
    deferrals: int
    seed: int
    episode: int
    batch_size: int


def traffic_schedule(config: ScenarioConfig, seed: int, episode: int = 0, batch_size: int = 1) -> Schedule:
    """The spawns of airspace ``episode`` of ``AirspaceEnv(config, batch_size=[batch_size], seed=seed)``
    over one episode (``config.horizon`` steps with the hold action, i.e. no control)."""
    from torchrl_suas.envs.airspace import HOLD_ACTION, AirspaceEnv
    from torchrl_suas.envs.keys import ACTION_KEY

    if not 0 <= episode < batch_size:
        raise ValueError(f"episode: must be in [0, batch_size = {batch_size}), got {episode}")
    env = AirspaceEnv(config, batch_size=[batch_size], seed=seed)
    td = env.reset()
    hold = torch.full((batch_size, config.n_slots), HOLD_ACTION, dtype=torch.long)
    flights: list[Flight] = []
    for _ in range(config.horizon):
        td.set(ACTION_KEY, hold)
        env.step(td)
        b = episode
        new = (env.active[b] & (env.spawn_time[b] == env.time[b])).nonzero().flatten().tolist()
        for s in sorted(new, key=lambda s: int(env.flight_id[b, s])):
            flights.append(Flight(int(env.flight_id[b, s]), int(env.route[b, s]), float(env.time[b]),
                                  float(env.pos[b, s, 0]), float(env.pos[b, s, 1]), float(env.psi[b, s]),
                                  float(env.speed[b, s])))
    deferrals = int(env.metrics.as_tensordict((batch_size,))["deferrals"][episode])
    wind = env.wind[episode].tolist()
    return Schedule(tuple(flights), (float(wind[0]), float(wind[1])), deferrals, seed, episode, batch_size)


def _timestamp(t: float) -> str:
    h, rest = divmod(t, 3600.0)
    m, s = divmod(rest, 60.0)
    return f"{int(h):02d}:{int(m):02d}:{s:05.2f}"


def _latlon(config: ScenarioConfig, x: float, y: float) -> tuple[float, float]:
    lat, lon = config.network.to_latlon(torch.tensor([x, y], dtype=torch.float64)).tolist()
    return lat, lon


def _wpt_name(label: str) -> str:
    name = "".join(c if c.isalnum() else "_" for c in label.upper())
    return name or "WPT"


def wind_command(latlon: tuple[float, float], wind: tuple[float, float], digits: int = 6) -> str:
    """BlueSky 1.1.1's ``WIND lat lon dir spd`` (one wind at all altitudes) for the wind vector
    ``wind = (east, north)`` in m/s: ``dir`` is where the wind blows FROM, in degrees clockwise from
    north, and ``spd`` is in kt, both with ``digits`` decimals."""
    we, wn = wind
    wdir = math.degrees(math.atan2(-we, -wn)) % 360.0
    return f"WIND {latlon[0]:.8f} {latlon[1]:.8f} {wdir:.{digits}f} {math.hypot(we, wn) / KT:.{digits}f}"


def scenario_lines(config: ScenarioConfig, schedule: Schedule) -> list[str]:
    """The ``.scn`` lines of ``schedule`` (comments first, then time-stamped stack commands)."""
    alt_m = config.altitude_ft * FT
    net = config.network
    lat0, lon0 = net.anchor_latlon
    lines = [
        "# torchrl-suas scenario (torchrl_suas.envs.bluesky.export_scenario)",
        f"# traffic of airspace episode={schedule.episode} of AirspaceEnv(batch_size=[{schedule.batch_size}], "
        f"seed={schedule.seed}), {config.horizon} steps of {config.dt:g} s, no control; "
        f"{len(schedule.flights)} flights, {schedule.deferrals} deferred arrivals",
        f"# local frame origin (x east, y north, m) at lat {lat0}, lon {lon0}; aircraft type {AIRCRAFT_TYPE} "
        f"at {config.altitude_ft:g} ft",
        f"# ZONER = detection radius d_r {config.detection_radius:g} m (our LOS); "
        f"NMAC radius d_pz {config.nmac_radius:g} m",
        f"# speeds: CAS (kt) of TAS {config.cruise_speed:g} m/s at {config.altitude_ft:g} ft ISA; "
        "aircraft are not deleted at their destination",
    ]
    t0 = _timestamp(0.0)
    cmds = [f"DT {config.dt:g}", "ASAS ON", f"ZONER {config.detection_radius / NM:.6f}", f"ZONEDH {ZONE_DH_FT:g}",
            f"PAN {lat0:.8f} {lon0:.8f}"]
    if math.hypot(*schedule.wind) > 0:
        cmds.append(wind_command(net.anchor_latlon, schedule.wind, digits=4))
    for label, (x, y) in net.waypoint_positions().items():
        lat, lon = _latlon(config, x, y)
        cmds.append(f"DEFWPT {_wpt_name(label)} {lat:.8f} {lon:.8f}")
    lines += [f"{t0}>{c}" for c in cmds]
    for f in schedule.flights:
        ts = _timestamp(f.time)
        lat, lon = _latlon(config, f.x, f.y)
        cas = tas_to_cas(f.speed, alt_m) / KT
        lines.append(f"{ts}>CRE {f.acid} {AIRCRAFT_TYPE} {lat:.8f} {lon:.8f} {compass_heading(f.psi):.4f} "
                     f"{config.altitude_ft:g} {cas:.4f}")
        lines.append(f"{ts}>ADDWPT {f.acid} FLYOVER")
        for wx, wy in net.routes[f.route].waypoints[1:]:
            wlat, wlon = _latlon(config, wx, wy)
            lines.append(f"{ts}>ADDWPT {f.acid} {wlat:.8f} {wlon:.8f}")
    return lines


def export_scenario(config: ScenarioConfig | None, path: str | Path, seed: int, episode: int = 0,
                    batch_size: int = 1) -> Schedule:
    """Write one episode of our scenario as the BlueSky scenario file ``path`` (``.scn``).

    Args:
        config: the scenario (default :class:`ScenarioConfig`).
        path: the file to write (replaced if it exists; a missing parent folder is made).
        seed: seed of the ``AirspaceEnv`` that draws the traffic.
        episode: which airspace of the batch: the traffic is that of airspace ``episode`` of
            ``AirspaceEnv(config, batch_size=[batch_size], seed=seed)`` from its first reset, the
            way ``evaluate`` seeds a rollout (seed ``eval_seed + start``, airspace ``episode`` of its
            batch of ``batch_size``). ``0 <= episode < batch_size``.
        batch_size: the number of airspaces of that seeded batch (default 1: ``episode`` must be 0).

    The file holds ``DT``, ``ASAS ON``, ``ZONER`` (our detection radius, the LOS radius of our
    metrics), ``ZONEDH``, ``PAN``, ``WIND`` (if any), a ``DEFWPT`` per route waypoint, and per flight
    a ``CRE`` at its spawn time (origin, heading, altitude, CAS) followed by ``ADDWPT FLYOVER`` and
    one ``ADDWPT`` per waypoint of its route. Returns the :class:`Schedule` written.
    """
    config = ScenarioConfig() if config is None else config
    schedule = traffic_schedule(config, seed, episode, batch_size)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("\n".join(scenario_lines(config, schedule)) + "\n")
    tmp.replace(path)
    return schedule


def read_scenario(path: str | Path) -> list[tuple[float, str, list[str]]]:
    """The stack commands of a ``.scn`` file: ``(time s, COMMAND, [args])`` in file order (comments
    and blank lines skipped; arguments split on blanks and commas, as BlueSky's stack does)."""
    out = []
    for raw in Path(path).read_text().splitlines():
        line = raw.split("#")[0].strip()
        if not line:
            continue
        stamp, _, cmd = line.partition(">")
        h, m, s = stamp.strip().split(":")
        words = shlex.split(cmd.replace(",", " "))
        out.append((int(h) * 3600.0 + int(m) * 60.0 + float(s), words[0].upper(), words[1:]))
    return out


def init_bluesky(workdir: str | Path):
    """Start BlueSky headless in this process (its state is global: one simulator per process), with
    its working folder (``settings.cfg``, navdata cache, output) in ``workdir`` instead of ``~/bluesky``.
    Needs the ``[bluesky]`` extra. Returns the ``bluesky`` module; a second call reuses it."""
    try:
        import bluesky as bs
    except ImportError as err:  # pragma: no cover - depends on the extra
        raise ImportError("BlueSky is not installed: pip install -c constraints.txt -e '.[bluesky]'") from err
    if getattr(bs, "_torchrl_suas_workdir", None) is None:
        workdir = Path(workdir)
        workdir.mkdir(parents=True, exist_ok=True)
        bs.init(mode="sim", detached=True, workdir=str(workdir))
        bs._torchrl_suas_workdir = str(workdir)
    return bs
