"""``BlueSkyAirspaceEnv`` (BlueSky flies the aircraft of our airspace): the same specs as ``AirspaceEnv``,
a no-control episode within the cross-check's tolerances of ours, speed commands in BlueSky's units,
the GPS-spoofing transform and a policy on top, and ``evaluate simulator=bluesky``.

BlueSky is the ``[bluesky]`` extra of the README's test install: a missing BlueSky fails here."""

from __future__ import annotations

import csv
import math
import statistics

import bluesky  # noqa: F401  (the extra is installed by the README's test command)
import pytest
import torch
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from torchrl_suas.cli import main
from torchrl_suas.envs import AirspaceEnv, RandomPolicy, Route, RouteNetwork, ScenarioConfig
from torchrl_suas.envs.bluesky import KT, FT, cas_to_tas
from torchrl_suas.envs.bluesky_env import BlueSkyAirspaceEnv, local_xy
from torchrl_suas.envs.keys import ACTION_KEY, CLEAN_OBS_KEY, CORRUPTED_KEY, OBS_KEY
from torchrl_suas.experiments.crosscheck import (TARGETS, compare_episodes, compare_flights, no_control_summary,
                                                 trace_episode)
from torchrl_suas.models.compact import ActiveAgentsPolicy
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.pretrained import shipped_path
from torchrl_suas.transforms import airspace_spoof_transform


def small_network(scale: float = 0.15) -> RouteNetwork:
    """The paper's network (crossing at WP1, 45-degree turns, merge at WP7) scaled down, so that
    flights complete, cross and merge within a 100-step episode."""
    a = [(0, 0), (1500, 1500), (3000, 3000), (5000, 3000), (6500, 1500), (8000, 1500)]
    b = [(0, 3000), (1500, 1500), (3000, 0), (4000, 0), (5000, 0), (6500, 1500), (8000, 1500)]
    sc = lambda pts: tuple((x * scale, y * scale) for x, y in pts)  # noqa: E731
    return RouteNetwork((Route("A", sc(a), ("OA", "W1", "W2", "W3", "W7", "W8")),
                         Route("B", sc(b), ("OB", "W1", "W4", "W5", "W6", "W7", "W8"))))


#: 100 steps of crossing and merging traffic on the scaled network (no deferred arrival).
DENSE = ScenarioConfig(horizon=100, n_slots=32, min_headway=8.0, arrival_rate=0.07, network=small_network())


def test_specs_are_airspace_envs_and_check_env_specs_passes(bs):
    env = BlueSkyAirspaceEnv(DENSE, seed=0)
    ref = AirspaceEnv(DENSE, batch_size=[1], seed=0)
    for name in ("full_observation_spec", "full_action_spec", "full_reward_spec", "full_done_spec"):
        assert getattr(env, name) == getattr(ref, name), name
    check_env_specs(env)
    with pytest.raises(ValueError, match="batch_size"):
        BlueSkyAirspaceEnv(DENSE, batch_size=[2])
    with pytest.raises(ValueError, match="waypoint_mode"):
        BlueSkyAirspaceEnv(DENSE, waypoint_mode="FLYTURN")


def test_local_frame_is_the_inverse_of_to_latlon():
    net = small_network()
    xy = torch.tensor([[0.0, 0.0], [1200.0, -450.0], [-3.5, 8000.0]], dtype=torch.float64)
    ll = net.to_latlon(xy)
    assert local_xy(net, ll[:, 0].numpy(), ll[:, 1].numpy()) == pytest.approx(xy.numpy(), abs=1e-6)


def test_no_control_episode_is_within_the_crosscheck_tolerances(bs):
    ours = trace_episode(AirspaceEnv(DENSE, batch_size=[1], seed=3))
    theirs = trace_episode(BlueSkyAirspaceEnv(DENSE, seed=3))
    # the same traffic: the same flights, on the same routes
    assert set(ours.tracks) == set(theirs.tracks) and len(ours.tracks) >= 12
    assert ours.metrics["spawned"] == theirs.metrics["spawned"] and ours.metrics["deferrals"] == 0
    flights = compare_flights(ours, theirs)
    assert all(f["steps"] == f["steps_ours"] or f["arrival_ours"] is not None for f in flights)
    assert sum(f["arrival_ours"] is not None for f in flights) >= 3  # flights flew every turn to the end
    per_flight_max = [f["max_diff_m"] for f in flights]
    assert statistics.median(per_flight_max) <= TARGETS["position_m"]
    assert max(per_flight_max) <= 2 * TARGETS["position_m"]
    assert ours.metrics["nmac_events"] >= 2  # crossing and merging traffic
    assert ours.metrics["nmac_events"] == theirs.metrics["nmac_events"]
    assert abs(ours.metrics["min_separation"] - theirs.metrics["min_separation"]) <= TARGETS["min_separation_m"]
    assert ours.metrics["completed_flights"] == theirs.metrics["completed_flights"]
    # BlueSky's own conflict detection (ZONER = our detection radius; one step behind, on the positions
    # before its move) sees about the LOS events our metrics count on its positions
    assert abs(theirs.bluesky_los_events - theirs.metrics["los_events"]) <= 0.15 * theirs.metrics["los_events"]
    episode = compare_episodes(ours, theirs)
    assert episode["nmac_tracks_ours"] == episode["nmac_tracks_bluesky"] == ours.metrics["nmac_events"]
    rows = no_control_summary(flights, [episode])
    assert [r["met"] for r in rows if r["met"] is not None] == [True] * 5


def test_speed_commands_fly_our_tas_in_one_step(bs):
    """Random speed changes: BlueSky's TAS is the selected speed after every step (rotorcraft
    acceleration 3.5 m/s^2 > 2.57 m/s per step), SPD carries the CAS of that TAS, and the tracks stay
    within the position tolerance of ours under the same action sequence."""
    cfg = ScenarioConfig(horizon=60, n_slots=16, min_headway=4.0, arrival_rate=0.1, network=small_network())
    theirs = BlueSkyAirspaceEnv(cfg, seed=9)
    traces = []
    for env in (AirspaceEnv(cfg, batch_size=[1], seed=9), theirs):
        policy = RandomPolicy(seed=3)
        traces.append(trace_episode(env, policy=policy))
        a = env.active[0]
        assert a.sum() >= 5
        assert (env.speed[0][a] - 20.0).abs().max() > 5.0  # the speeds did change
    assert (theirs.speed - theirs.selected_speed)[theirs.active].abs().max() < 1e-3
    traf = bs.traf
    i = traf.id2idx(f"UAS{int(theirs.flight_id[0, theirs.active[0]][0]):04d}")
    assert cas_to_tas(float(traf.cas[i]), cfg.altitude_ft * FT) == pytest.approx(float(traf.tas[i]), abs=1e-3)
    assert float(traf.cas[i]) / KT < float(traf.tas[i]) / KT  # CAS < TAS at 300 ft: the commanded unit matters
    flights = compare_flights(*traces)
    assert statistics.median(f["max_diff_m"] for f in flights) <= TARGETS["position_m"]


def test_wind_reaches_bluesky_and_both_crab_along_the_routes(bs):
    cfg = ScenarioConfig(horizon=100, n_slots=32, min_headway=8.0, arrival_rate=0.07, network=small_network(),
                         wind_east=3.0, wind_north=-2.0)
    ours = trace_episode(AirspaceEnv(cfg, batch_size=[1], seed=3))
    env = BlueSkyAirspaceEnv(cfg, seed=3)
    theirs = trace_episode(env)  # a WIND command BlueSky rejects raises (the settings check)
    assert bs.traf.wind.winddim > 0
    i = bs.traf.id2idx(env._acid[int(env.active[0].nonzero()[0])])
    assert float(bs.traf.windeast[i]) == pytest.approx(3.0, abs=1e-3)
    assert float(bs.traf.windnorth[i]) == pytest.approx(-2.0, abs=1e-3)
    flights = compare_flights(ours, theirs)
    assert statistics.median(f["max_diff_m"] for f in flights) <= TARGETS["position_m"]


def test_transform_and_shipped_policy_on_top(bs):
    env = BlueSkyAirspaceEnv(DENSE, seed=2)
    model = load_actor_critic(shipped_path("nominal"), env)
    teacher = load_actor_critic(shipped_path("nominal"), env)
    spoofed = TransformedEnv(env, airspace_spoof_transform(teacher.critic, corruption_prob=0.5, seed=0))
    check_env_specs(spoofed)
    policy = ActiveAgentsPolicy(model.policy)
    td = spoofed.rollout(30, policy, break_when_any_done=False)
    assert td.get(("next", *OBS_KEY)).shape == (1, 30, DENSE.n_slots, 1 + DENSE.max_intruders, 6)
    corrupted = td.get(("next", *CORRUPTED_KEY))[..., 0]
    clean, seen = td.get(("next", *CLEAN_OBS_KEY)), td.get(("next", *OBS_KEY))
    mask = td.get(("next", "agents", "mask"))
    assert (corrupted & mask).any() and (~corrupted & mask).any()
    assert torch.equal(seen[~corrupted], clean[~corrupted])
    assert not torch.equal(seen[corrupted & mask], clean[corrupted & mask])
    assert (td.get(("agents", "action"))[mask] != 1).any()  # the policy does command speeds


def test_one_simulator_per_process(bs):
    first, second = BlueSkyAirspaceEnv(DENSE, seed=0), BlueSkyAirspaceEnv(DENSE, seed=1)
    td = first.reset()
    second.reset()
    with pytest.raises(RuntimeError, match="one simulation per process"):
        first.step(td.set(ACTION_KEY, torch.ones(1, DENSE.n_slots, dtype=torch.long)))


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_evaluate_simulator_bluesky_meets_the_traffic_of_airspace_max_batch_1(bs, tmp_path, capsys):
    common = ["policies=[no_control,nominal]", "corruption_probs=[0,0.5]", "episodes=1", "env.horizon=80",
              "env.n_slots=16", "env.min_headway=4", "env.arrival_rate=0.1", "workers=1", "threads=1", "plot=false",
              "progress=false", "bootstrap_reps=100"]
    assert main(["evaluate", "simulator=bluesky", *common, f"run_dir={tmp_path / 'bs'}"]) == 0
    assert main(["evaluate", "simulator=airspace", "max_batch=1", *common, f"run_dir={tmp_path / 'ours'}"]) == 0
    theirs, ours = _rows(tmp_path / "bs" / "episodes.csv"), _rows(tmp_path / "ours" / "episodes.csv")
    key = lambda r: (r["policy"], r["R"], r["episode"])  # noqa: E731
    assert sorted(map(key, theirs)) == sorted(map(key, ours)) and len(ours) == 4
    ours = {key(r): r for r in ours}
    for r in theirs:
        o = ours[key(r)]
        assert r["spawned"] == o["spawned"] and float(r["spawned"]) >= 4  # the same traffic
        assert abs(float(r["min_separation"]) - float(o["min_separation"])) <= 5.0
    assert main(["evaluate", "simulator=flightgear", f"run_dir={tmp_path / 'bad'}"]) == 2
    err = capsys.readouterr().err
    assert "simulator" in err and "airspace" in err and not (tmp_path / "bad").exists()
