"""BlueSky bridge: ``export_scenario`` / ``torchrl-suas export-scenario`` write one episode of our traffic
as a ``.scn`` file (checked by parsing it back against an independent AirspaceEnv rollout), and BlueSky
(the ``[bluesky]`` extra) runs that file with the expected aircraft at the expected times."""

from __future__ import annotations

import math

import pytest
import torch

from torchrl_suas.cli import main
from torchrl_suas.envs import AirspaceEnv, ScenarioConfig
from torchrl_suas.envs.airspace import HOLD_ACTION
from torchrl_suas.envs.bluesky import (AIRCRAFT_TYPE, KT, NM, FT, cas_to_tas, compass_heading, export_scenario,
                                       read_scenario, tas_to_cas)
from torchrl_suas.envs.keys import ACTION_KEY

SMALL = ScenarioConfig(horizon=200, n_slots=8, min_headway=5.0, arrival_rate=0.08)


def spawn_counts(config, seed, batch):
    """``{time: spawns}`` per airspace, from the ``episode/spawned`` counter of a plain no-control rollout."""
    env = AirspaceEnv(config, batch_size=[batch], seed=seed)
    td = env.reset()
    prev, out = torch.zeros(batch), [dict() for _ in range(batch)]
    for step in range(1, config.horizon + 1):
        td.set(ACTION_KEY, torch.full((batch, config.n_slots), HOLD_ACTION))
        td = env.step(td)["next"]
        now = td["episode", "spawned"]
        for b in range(batch):
            if now[b] > prev[b]:
                out[b][float(step) * config.dt] = int(now[b] - prev[b])
        prev = now.clone()
    return out


def latlon(config, xy):
    return config.network.to_latlon(torch.tensor(xy, dtype=torch.float64)).tolist()


def flights_of(commands):
    """``acid -> {"time", "cre" args, "wpts" [(lat, lon)]}`` of a parsed scenario."""
    flights = {}
    for t, cmd, args in commands:
        if cmd == "CRE":
            flights[args[0]] = {"time": t, "cre": args, "wpts": []}
        elif cmd == "ADDWPT" and len(args) == 3:
            assert flights[args[0]]["time"] == t
            flights[args[0]]["wpts"].append((float(args[1]), float(args[2])))
    return flights


@pytest.mark.parametrize("seed,episode,batch", [(3, 0, 1), (5, 1, 2)])
def test_scn_is_the_airspace_env_schedule_and_routes(tmp_path, seed, episode, batch):
    cfg = SMALL
    path = tmp_path / "episode.scn"
    schedule = export_scenario(cfg, path, seed=seed, episode=episode, batch_size=batch)
    commands = read_scenario(path)
    flights = flights_of(commands)
    # the CRE times are the spawns of airspace `episode` of a batch of `batch` seeded `seed`
    expected = spawn_counts(cfg, seed, batch)[episode]
    assert sum(expected.values()) == len(flights) == len(schedule.flights) >= 5
    times = {}
    for f in flights.values():
        times[f["time"]] = times.get(f["time"], 0) + 1
    assert times == expected
    origins = {tuple(round(v, 8) for v in latlon(cfg, r.waypoints[0])): k for k, r in enumerate(cfg.network.routes)}
    for f in flights.values():
        acid, actype, lat, lon, hdg, alt, cas = f["cre"]
        assert actype == AIRCRAFT_TYPE and float(alt) == cfg.altitude_ft
        route = cfg.network.routes[origins[(round(float(lat), 8), round(float(lon), 8))]]
        (x0, y0), (x1, y1) = route.waypoints[:2]
        assert float(hdg) == pytest.approx(compass_heading(math.atan2(y1 - y0, x1 - x0)), abs=1e-3)
        assert cas_to_tas(float(cas) * KT, cfg.altitude_ft * FT) == pytest.approx(cfg.cruise_speed, abs=1e-3)
        want = [v for p in route.waypoints[1:] for v in latlon(cfg, p)]
        assert [v for p in f["wpts"] for v in p] == pytest.approx(want, abs=1e-8)
    setup = {cmd: args for t, cmd, args in commands if t == 0.0}
    assert setup["DT"] == ["1"] and setup["ASAS"] == ["ON"]
    assert float(setup["ZONER"][0]) * NM == pytest.approx(cfg.detection_radius, abs=0.01)
    names = [cmd for _, cmd, _ in commands]
    assert names.index("ZONER") > names.index("ASAS")  # ASAS ON resets the zone radius
    defined = {args[0]: (float(args[1]), float(args[2])) for _, cmd, args in commands if cmd == "DEFWPT"}
    for label, xy in cfg.network.waypoint_positions().items():
        assert defined[label] == pytest.approx(tuple(latlon(cfg, xy)), abs=1e-8)


def test_wind_is_written_as_blowing_from_in_knots(tmp_path):
    cfg = ScenarioConfig(horizon=60, wind_east=3.0)
    export_scenario(cfg, tmp_path / "w.scn", seed=0)
    (wind,) = [args for _, cmd, args in read_scenario(tmp_path / "w.scn") if cmd == "WIND"]
    assert len(wind) == 4  # lat lon dir spd: BlueSky 1.1.1 rejects the altitude-layer form "lat lon * dir spd"
    assert float(wind[2]) == pytest.approx(270.0) and float(wind[3]) * KT == pytest.approx(3.0, abs=1e-3)


def test_tas_cas_round_trip_and_low_altitude_values():
    for tas in (7.5, 20.0, 36.0):
        assert cas_to_tas(tas_to_cas(tas, 91.44), 91.44) == pytest.approx(tas, rel=1e-9)
    assert tas_to_cas(20.0, 0.0) == pytest.approx(20.0, rel=1e-6)
    assert tas_to_cas(20.0, 91.44) < 20.0


def test_cli_writes_the_file_and_refuses_bad_input_before_writing(tmp_path, capsys):
    out = tmp_path / "sub" / "ep.scn"
    args = ["seed=2", f"out={out}", "env.horizon=100"]
    assert main(["export-scenario", *args]) == 0 and out.is_file()
    assert "flights" in capsys.readouterr().out
    first = out.read_text()
    assert main(["export-scenario", *args]) == 2
    assert "out:" in capsys.readouterr().err
    assert main(["export-scenario", *args, "overwrite=true"]) == 0 and out.read_text() == first
    for bad, key in [(["episode=1"], "episode:"), (["batch=0"], "batch:"), (["seed=-1"], "seed:"),
                     (["env.horizon=0"], "env.horizon"), (["env.nope=1"], "env.nope")]:
        target = tmp_path / f"bad{len(list(tmp_path.iterdir()))}.scn"
        capsys.readouterr()
        assert main(["export-scenario", f"out={target}", *bad]) == 2
        assert key in capsys.readouterr().err and not target.exists()
    assert main(["export-scenario", f"out={tmp_path / 'x.txt'}"]) == 2
    assert "out:" in capsys.readouterr().err and not (tmp_path / "x.txt").exists()


# ---------------------------------------------------------------------------------------- BlueSky
# The [bluesky] extra is in the README's test install: a missing BlueSky fails here, it is not skipped.
import bluesky  # noqa: E402,F401


def test_bluesky_runs_the_exported_file_with_our_aircraft_at_our_times(bs, tmp_path):
    cfg = SMALL
    path = tmp_path / "run.scn"
    schedule = export_scenario(cfg, path, seed=3)
    bs.stack.stack(f"IC {path}")
    spawn = {f.acid: f.time for f in schedule.flights}
    first_seen = {}
    for _ in range(cfg.horizon + 2):
        bs.sim.step()
        now = float(bs.sim.simt)
        ids = set(bs.traf.id)
        # a CRE at time t is executed at the start of the step from t to t + 1 s
        assert ids == {a for a, t in spawn.items() if t < now}, now
        for i, acid in enumerate(bs.traf.id):
            first_seen.setdefault(acid, (now, float(bs.traf.lat[i]), float(bs.traf.lon[i])))
    assert bs.sim.simdt == pytest.approx(1.0)
    assert len(first_seen) == len(schedule.flights) >= 5
    assert set(bs.traf.type) == {AIRCRAFT_TYPE}
    assert float(bs.traf.cd.rpz[0]) == pytest.approx(cfg.detection_radius, abs=0.01)
    assert float(bs.traf.perf.vmax[0]) >= cfg.speed_max and float(bs.traf.perf.vmin[0]) <= cfg.speed_min
    for f in schedule.flights:
        t, lat, lon = first_seen[f.acid]
        assert t == f.time + cfg.dt
        # one step of cruise from the route origin
        lat0, lon0 = latlon(cfg, (f.x, f.y))
        d = math.hypot((lat - lat0) * math.pi / 180 * 6371008.8,
                       (lon - lon0) * math.pi / 180 * 6371008.8 * math.cos(math.radians(lat0)))
        assert d == pytest.approx(cfg.cruise_speed * cfg.dt, abs=0.5)
    tas = bs.traf.tas[: len(schedule.flights)]
    assert float(abs(tas - cfg.cruise_speed).max()) < 0.05
