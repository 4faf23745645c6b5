"""``BlueSkyAirspaceEnv``: :class:`~torchrl_suas.envs.AirspaceEnv` with BlueSky flying the aircraft.

The env has the same specs, keys, traffic generator, observation, reward and metrics as
``AirspaceEnv`` (it subclasses it) at ``batch_size=[1]``; only the kinematics (``_move``) are
BlueSky's. One step of the env, in order:

1. Speed: the policy's speed change ``u`` moves each aircraft's *selected* speed,
   ``v_sel' = clip(v_sel + u, speed_min, speed_max)`` (TAS, m/s); a changed one is sent to BlueSky as
   ``SPD acid <CAS kt>`` (the CAS of that TAS at ``config.altitude_ft`` in the ISA, :func:`tas_to_cas`,
   so BlueSky flies our TAS).
2. BlueSky steps ``config.dt`` (``DT 1``): its autopilot (LNAV along the flight plan of ``ADDWPT``
   waypoints, ``waypoint_mode`` FLYBY or FLYOVER), its performance model (OpenAP rotorcraft
   :data:`AIRCRAFT_TYPE`: acceleration limit 3.5 m/s^2, bank ``bank_deg``) and its integration of
   lat/lon move the aircraft.
3. Read-back: position (lat/lon to our local frame, :func:`local_xy`, the inverse of
   ``RouteNetwork.to_latlon``), TAS and heading of every aircraft from ``bs.traf``.
4. Route progress by our rule on BlueSky's positions: the active waypoint is passed once the
   aircraft is beyond the line through it perpendicular to its leg, or once BlueSky's own
   autopilot has switched to a later waypoint (a fly-by turn starts before the waypoint); passing
   the destination this way terminates the flight (it is ``DEL``eted from BlueSky) and frees its
   slot. ``d_g`` = distance to the active waypoint + route length after it, as in ``AirspaceEnv``.

Spawns are ``AirspaceEnv``'s (same seed, same arrival draws): a spawned flight is ``CRE``ated at its
route origin at cruise speed with its waypoints, and starts moving in the next step, as in
``AirspaceEnv``. So with the hold action the traffic is that of ``AirspaceEnv(config,
batch_size=[1], seed=seed)`` (see :mod:`torchrl_suas.envs.bluesky` for the dependence on the batch
size).

BlueSky's state is global: one simulator per process, shared by every ``BlueSkyAirspaceEnv`` of
the process; the env that reset last owns it, and stepping any other raises ``RuntimeError``.
BlueSky (GPL-3.0, the ``[bluesky]`` extra) is imported when the env is built, never at import time.
"""

from __future__ import annotations

import contextlib
import io
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import torch

from torchrl_suas.envs.airspace import AirspaceEnv
from torchrl_suas.envs.bluesky import (AIRCRAFT_TYPE, FT, KT, NM, ZONE_DH_FT, compass_heading, init_bluesky, tas_to_cas,
                                    wind_command)
from torchrl_suas.envs.config import ScenarioConfig
from torchrl_suas.envs.routes import EARTH_RADIUS_M, RouteNetwork

__all__ = ["BlueSkyAirspaceEnv", "WAYPOINT_MODES", "default_workdir", "local_xy", "start_bluesky"]

WAYPOINT_MODES = ("FLYBY", "FLYOVER")
#: The env whose episode BlueSky's global state holds (the last one reset in this process).
_OWNER: list = [None]


def default_workdir() -> Path:
    """BlueSky's working folder (settings, navdata cache, output) unless one is given: a folder of
    the system's temporary directory shared by this user's processes, so the navdata cache is built
    once. ``TORCHRL_SUAS_BLUESKY_DIR`` overrides it."""
    env = os.environ.get("TORCHRL_SUAS_BLUESKY_DIR")
    return Path(env) if env else Path(tempfile.gettempdir()) / f"torchrl-suas-bluesky-{os.getuid()}"


def start_bluesky(workdir: str | Path | None = None):
    """:func:`~torchrl_suas.envs.bluesky.init_bluesky` in ``workdir`` (default :func:`default_workdir`),
    under a file lock so that worker processes starting together do not build its cache at once."""
    from filelock import FileLock

    started = sys.modules.get("bluesky")
    if started is not None and getattr(started, "_torchrl_suas_workdir", None) is not None:
        return started  # BlueSky runs in this process already (its first workdir stays)
    workdir = Path(workdir) if workdir is not None else default_workdir()
    workdir.mkdir(parents=True, exist_ok=True)
    with FileLock(str(workdir / ".init.lock")), _quiet():
        return init_bluesky(workdir)


@contextlib.contextmanager
def _quiet():
    """Silence BlueSky's start-up and reset messages (printed to stdout); shown if it raises."""
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out):
            yield
    except BaseException:
        print(out.getvalue(), end="")
        raise


def local_xy(network: RouteNetwork, lat, lon) -> np.ndarray:
    """Degrees ``lat, lon`` (arrays) to local metres ``[..., 2]`` (east, north): the exact inverse of
    :meth:`~torchrl_suas.envs.routes.RouteNetwork.to_latlon` (equirectangular about the anchor)."""
    lat0, lon0 = network.anchor_latlon
    y = np.radians(np.asarray(lat, dtype=np.float64) - lat0) * EARTH_RADIUS_M
    x = np.radians(np.asarray(lon, dtype=np.float64) - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
    return np.stack([x, y], -1)


class BlueSkyAirspaceEnv(AirspaceEnv):
    """``AirspaceEnv`` (one airspace) whose aircraft are flown by BlueSky (module docstring).

    Args:
        config, seed: as :class:`~torchrl_suas.envs.AirspaceEnv`.
        batch_size: must be ``[1]`` (BlueSky holds one airspace per process).
        device: must be the CPU.
        workdir: BlueSky's working folder (default :func:`default_workdir`); used by the first env
            of the process only (BlueSky starts once).
        waypoint_mode: ``FLYBY`` (BlueSky's default: the turn starts before the waypoint, cutting
            the corner) or ``FLYOVER`` (the turn starts over the waypoint, overshooting outward).
        bank_deg: nominal bank angle of BlueSky's turns (``BANK``); None keeps BlueSky's 25 deg.
        conflict_detection: ``ASAS ON`` (state-based detection, no resolution) with ``ZONER`` =
            ``config.detection_radius``; BlueSky's own LOS entries are counted in
            :attr:`bluesky_los_events`. The kinematics do not depend on it.
    """

    def __init__(self, config: ScenarioConfig | None = None, batch_size=(1,), device="cpu", seed: int | None = None,
                 *, workdir: str | Path | None = None, waypoint_mode: str = "FLYBY", bank_deg: float | None = None,
                 conflict_detection: bool = True):
        size = [batch_size] if isinstance(batch_size, int) else list(batch_size)
        if size != [1]:
            raise ValueError(f"batch_size: BlueSkyAirspaceEnv holds one airspace (batch_size=[1]), got {size}")
        if torch.device(device).type != "cpu":
            raise ValueError(f"device: BlueSkyAirspaceEnv runs on the CPU, got {device!r}")
        if waypoint_mode not in WAYPOINT_MODES:
            raise ValueError(f"waypoint_mode: must be one of {WAYPOINT_MODES}, got {waypoint_mode!r}")
        if bank_deg is not None and not 0.0 < bank_deg < 90.0:
            raise ValueError(f"bank_deg: must be in (0, 90) degrees or None, got {bank_deg!r}")
        super().__init__(config, batch_size=[1], device="cpu", seed=seed)
        self.waypoint_mode, self.bank_deg, self.conflict_detection = waypoint_mode, bank_deg, conflict_detection
        self.bs = start_bluesky(workdir)
        self._alt_m = self.config.altitude_ft * FT
        self._acid: list[str | None] = [None] * self.n_slots
        self._bs_leg_offset = torch.zeros(self.n_slots, dtype=torch.long)
        self.selected_speed = torch.zeros(1, self.n_slots)
        self.bluesky_los_events = 0
        self._bs_los: set = set()
        self._check_pending = True

    # ------------------------------------------------------------------ BlueSky commands
    def _stack(self, *commands: str) -> None:
        for command in commands:
            self.bs.stack.stack(command)

    def _own(self) -> None:
        if _OWNER[0] is not self:
            raise RuntimeError("BlueSkyAirspaceEnv: another BlueSkyAirspaceEnv of this process has reset BlueSky "
                               "since this one did (BlueSky holds one simulation per process); reset this env first")

    def _cas_kt(self, tas: float) -> float:
        return tas_to_cas(tas, self._alt_m) / KT

    def _latlon(self, xy) -> tuple[float, float]:
        lat, lon = self.config.network.to_latlon(torch.as_tensor(xy, dtype=torch.float64)).tolist()
        return lat, lon

    def _create(self, slot: int, xy, psi: float, speed: float, route: int, leg: int) -> None:
        """``CRE`` the flight of ``slot`` at ``xy`` (heading ``psi``, TAS ``speed``) with the waypoints
        ``leg..`` of ``route`` as its flight plan."""
        acid = f"UAS{int(self.flight_id[0, slot]):04d}"
        self._acid[slot] = acid
        self._bs_leg_offset[slot] = leg
        lat, lon = self._latlon(xy)
        cfg = self.config
        self._stack(f"CRE {acid} {AIRCRAFT_TYPE} {lat:.9f} {lon:.9f} {compass_heading(psi):.6f} "
                    f"{cfg.altitude_ft:g} {self._cas_kt(speed):.6f}")
        if self.bank_deg is not None:
            self._stack(f"BANK {acid} {self.bank_deg:g}")
        self._stack(f"ADDWPT {acid} {self.waypoint_mode}")
        for wx, wy in cfg.network.routes[route].waypoints[leg:]:
            wlat, wlon = self._latlon((wx, wy))
            self._stack(f"ADDWPT {acid} {wlat:.9f} {wlon:.9f}")

    def _settings(self) -> list[str]:
        cfg = self.config
        cmds = [f"DT {cfg.dt:g}"]
        if self.conflict_detection:
            # ASAS ON resets the protected-zone radius: ZONER / ZONEDH after it
            cmds += ["ASAS ON", "RESO OFF", f"ZONER {cfg.detection_radius / NM:.9f}", f"ZONEDH {ZONE_DH_FT:g}"]
        else:
            cmds += ["ASAS OFF"]
        wind = tuple(float(w) for w in self.wind[0])
        if math.hypot(*wind) > 0:
            cmds.append(wind_command(cfg.network.anchor_latlon, wind))
        return cmds

    # ------------------------------------------------------------------ AirspaceEnv hooks
    def _reset_envs(self, env_mask: torch.Tensor) -> None:
        super()._reset_envs(env_mask)  # our traffic generator, wind and metrics
        if not bool(env_mask[0]):
            return
        bs = self.bs
        with _quiet():
            bs.sim.reset()  # empty traffic, sim time 0, default settings
        self._stack(*self._settings())
        bs.sim.op()  # operate from the first step (BlueSky otherwise waits in INIT for traffic)
        _OWNER[0] = self
        self._acid = [None] * self.n_slots
        self.selected_speed.zero_()
        self.bluesky_los_events, self._bs_los = 0, set()
        self._check_pending = True

    def _init_aircraft(self, spawned: torch.Tensor, route: torch.Tensor) -> None:
        super()._init_aircraft(spawned, route)
        self.selected_speed = torch.where(spawned, self.speed, self.selected_speed)
        for slot in spawned[0].nonzero().flatten().tolist():
            self._create(slot, self.pos[0, slot].tolist(), float(self.psi[0, slot]), float(self.speed[0, slot]),
                         int(self.route[0, slot]), 1)

    def place_aircraft(self, env_index: int, slot: int, route: int, leg: int, xy, psi: float,
                       speed: float, last_command: float = 0.0) -> None:
        """As :meth:`AirspaceEnv.place_aircraft`, and ``CRE`` the aircraft in BlueSky with the
        waypoints ``leg..`` of ``route`` (call it after ``reset``)."""
        self._own()
        super().place_aircraft(env_index, slot, route, leg, xy, psi, speed, last_command)
        self.selected_speed[0, slot] = float(self.speed[0, slot])
        self._create(slot, xy, psi, speed, route, leg)

    def _read_back(self, slots: list[int]):
        """``(xy [k, 2] m, tas [k] m/s, psi [k] rad, BlueSky leg [k])`` of the aircraft in ``slots``."""
        traf = self.bs.traf
        idx = traf.id2idx([self._acid[s] for s in slots])
        missing = [self._acid[s] for s, i in zip(slots, idx) if i < 0]
        if missing:
            raise RuntimeError(f"BlueSkyAirspaceEnv: aircraft {missing} are not in BlueSky (a rejected command?)")
        xy = local_xy(self.config.network, traf.lat[idx], traf.lon[idx])
        hdg = np.radians(traf.hdg[idx])
        psi = np.arctan2(np.cos(hdg), np.sin(hdg))  # compass heading -> counter-clockwise from east
        bs_leg = [traf.ap.route[i].iactwp for i in idx]
        return xy, np.asarray(traf.tas[idx]), psi, torch.tensor(bs_leg, dtype=torch.long)

    def _move(self, command: torch.Tensor) -> torch.Tensor:
        """Steps 1-4 of the module docstring; returns the ``arrived`` mask ``[1, N]``."""
        self._own()
        cfg, rt, act = self.config, self.routes, self.active
        selected = torch.where(act, (self.selected_speed + command).clamp(cfg.speed_min, cfg.speed_max),
                               self.selected_speed)
        for slot in (act[0] & (selected[0] != self.selected_speed[0])).nonzero().flatten().tolist():
            self._stack(f"SPD {self._acid[slot]} {self._cas_kt(float(selected[0, slot])):.6f}")
        self.selected_speed = selected
        self.bs.sim.step()
        if self._check_pending:
            self._check_settings()
        self._count_bluesky_los()
        slots = act[0].nonzero().flatten().tolist()
        pos, speed, psi, leg = self.pos.clone(), self.speed.clone(), self.psi.clone(), self.leg.clone()
        if slots:
            xy, tas, heading, bs_leg = self._read_back(slots)
            s = torch.tensor(slots)
            pos[0, s] = torch.as_tensor(xy, dtype=pos.dtype)
            speed[0, s] = torch.as_tensor(tas, dtype=speed.dtype)
            psi[0, s] = torch.as_tensor(heading, dtype=psi.dtype)
            leg[0, s] = torch.maximum(leg[0, s], bs_leg + self._bs_leg_offset[s])
        n_wp = rt.n_waypoints[self.route]
        leg = torch.minimum(leg, n_wp - 1)  # BlueSky's switch to a later waypoint, never past the destination
        wp, leg_dir, _ = rt.lookup(self.route, leg)
        passed = act & (((wp - pos) * leg_dir).sum(-1) <= 0)
        arrived = passed & (leg + 1 >= n_wp)
        leg = torch.minimum(leg + passed.long(), n_wp - 1)
        target, _, remaining = rt.lookup(self.route, leg)
        flying = act & ~arrived
        dist = (target - pos).norm(dim=-1) + remaining
        self.dist_to_go = torch.where(flying, dist, torch.where(arrived, torch.zeros_like(dist), self.dist_to_go))
        self.speed, self.pos, self.leg, self.psi = speed, pos, torch.where(act, leg, self.leg), psi
        self.last_command = torch.where(act, command, self.last_command)
        for slot in arrived[0].nonzero().flatten().tolist():
            self._stack(f"DEL {self._acid[slot]}")
            self._acid[slot] = None
        return arrived

    def _check_settings(self) -> None:
        """After an episode's first step: the settings commands took effect (BlueSky reports a
        rejected command on stdout only)."""
        from bluesky.traffic.asas import ConflictDetection  # bs.traf.cd is a proxy of the selected method

        bs, cfg = self.bs, self.config
        problems = []
        if abs(bs.sim.simdt - cfg.dt) > 1e-9:
            problems.append(f"DT {cfg.dt:g} (simdt is {bs.sim.simdt})")
        if self.conflict_detection and (ConflictDetection.selected() is ConflictDetection
                                        or abs(bs.traf.cd.rpz_def - cfg.detection_radius) > 0.01):
            problems.append(f"ASAS ON / ZONER {cfg.detection_radius:g} m")
        if bool((self.wind != 0).any()) and bs.traf.wind.winddim == 0:
            problems.append("WIND")
        if problems:
            raise RuntimeError(f"BlueSkyAirspaceEnv: BlueSky did not take {', '.join(problems)}")
        self._check_pending = False

    def _count_bluesky_los(self) -> None:
        """Count BlueSky's LOS pairs that were not in LOS at the previous step (its detection runs
        at the start of a step, on the positions before the move)."""
        if not self.conflict_detection:
            return
        now = set(self.bs.traf.cd.lospairs_unique)
        self.bluesky_los_events += len(now - self._bs_los)
        self._bs_los = now
