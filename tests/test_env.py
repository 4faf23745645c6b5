"""AirspaceEnv: specs, dynamics (eq:single_dynamics), geometry, traffic, observation, reward, metrics."""

import math

import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from torchrl.collectors import Collector
from torchrl.envs.utils import check_env_specs

from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, RandomPolicy, Route, RouteNetwork, ScenarioConfig
from torchrl_suas.envs.airspace import nearest_within
from torchrl_suas.envs.reward import control_penalty, delay_penalty, reward, separation_penalty

HOLD, SLOW, FAST = 1, 0, 2
QUIET = dict(arrival_rate=0.0)  # no random arrivals: scripted aircraft only


def scripted_env(**overrides):
    env = AirspaceEnv(ScenarioConfig(**{**QUIET, **overrides}), batch_size=[1], seed=0)
    return env, env.reset()


def step(env, td, actions: dict[int, int]):
    action = torch.full((1, env.n_slots), HOLD, dtype=torch.long)
    for slot, a in actions.items():
        action[0, slot] = a
    td.set(("agents", "action"), action)
    return env.step(td)["next"]


# ---------------------------------------------------------------- API, specs, collectors
def test_check_env_specs_and_keys():
    env = AirspaceEnv(batch_size=[3], seed=0)
    check_env_specs(env)
    td = env.reset()
    n, m = env.n_slots, env.config.max_intruders
    assert td["agents", "observation"].shape == (3, n, 1 + m, 6)
    assert td["agents", "intruder_mask"].shape == (3, n, 1 + m)
    assert td["agents", "mask"].shape == (3, n)
    assert env.full_action_spec["agents", "action"].space.n == 3
    assert env.full_done_spec["agents", "terminated"].shape == (3, n, 1)


def test_default_constructor_and_rollout():
    env = AirspaceEnv()  # every argument optional (unseeded: traffic drawn from torch's global RNG)
    env.set_seed(0)  # seeded here so that an arrival within the rollout is certain, not likely
    td = env.rollout(120, NoControlPolicy(), break_when_any_done=False)
    assert td.batch_size == (1, 120)
    assert td["next", "agents", "reward"].shape == (1, 120, env.n_slots, 1)
    assert td["next", "agents", "mask"].any()


def test_collector_auto_resets_at_horizon():
    env = AirspaceEnv(ScenarioConfig(horizon=40, arrival_rate=1 / 31), batch_size=[2], seed=1)
    collector = Collector(env, RandomPolicy(seed=0), frames_per_batch=2 * 50, total_frames=2 * 100,
                          auto_register_policy_transforms=False)
    batches = list(collector)
    collector.shutdown()
    data = torch.cat(batches, dim=1)
    assert data.shape == (2, 100)
    truncated = data["next", "truncated"][0, :, 0]
    assert truncated.nonzero().squeeze(-1).tolist() == [39, 79]
    # the step after a horizon starts from an empty airspace with zeroed metrics
    assert not data["agents", "mask"][:, 40].any()
    assert (data["episode", "spawned"][:, 40] == 0).all()
    # aircraft that reach their destination are terminated without resetting the env
    assert data["next", "agents", "terminated"].sum() == 0  # 40 s is too short to arrive


def test_aircraft_terminate_at_destination_and_free_slot():
    env, td = scripted_env()
    env.place_aircraft(0, 0, route=0, leg=5, xy=(7985.0, 1500.0), psi=0.0, speed=20.0)
    nxt = step(env, td, {})
    assert nxt["agents", "terminated"][0, 0, 0]
    assert nxt["agents", "done"][0, 0, 0]
    assert not nxt["agents", "mask"][0, 0]
    assert not nxt["done"][0, 0]
    assert nxt["episode", "completed_flights"][0] == 1
    assert nxt["episode", "flight_hours"][0] == pytest.approx(1.0 / 3600)  # it flew the arrival step


# ---------------------------------------------------------------- dynamics
def test_one_step_matches_eq_single_dynamics_with_wind():
    wind = (2.0, -1.0)
    env, td = scripted_env(wind_east=wind[0], wind_north=wind[1])
    psi = math.pi / 4
    env.place_aircraft(0, 0, route=0, leg=1, xy=(100.0, 100.0), psi=psi, speed=20.0)
    row = step(env, td, {0: FAST})["agents", "observation"][0, 0, 0]
    v = 20.0 + 2.57
    x = 100.0 + (v * math.cos(psi) + wind[0]) * 1.0
    y = 100.0 + (v * math.sin(psi) + wind[1]) * 1.0
    chi = math.atan2(1500.0 - y, 1500.0 - x)  # direct-to WP1 with a wind-correction angle
    w_cross = -wind[0] * math.sin(chi) + wind[1] * math.cos(chi)
    psi_next = chi - math.asin(w_cross / v)
    d_g = math.hypot(1500.0 - x, 1500.0 - y) + 2 * 1500.0 * math.sqrt(2) + 2000.0 + 1500.0  # WP1 -> WP8
    expected = torch.tensor([x, y, psi_next, v, d_g, 2.57])
    torch.testing.assert_close(row, expected, rtol=0, atol=2e-3)


def test_calm_air_along_route_distance_is_eq_ab_single():
    env, td = scripted_env()
    env.place_aircraft(0, 0, route=0, leg=1, xy=(100.0, 100.0), psi=math.pi / 4, speed=20.0)
    before = env.dist_to_go[0, 0].item()
    row = step(env, td, {0: SLOW})["agents", "observation"][0, 0, 0]
    assert row[4].item() == pytest.approx(before - (20.0 - 2.57), abs=2e-3)
    assert row[2].item() == pytest.approx(math.pi / 4, abs=1e-6)  # heading constant along a leg


def test_waypoint_transition_updates_heading():
    env, td = scripted_env()
    # 10 m before WP2 (3000, 3000) on route A; the next leg WP2 -> WP3 (5000, 3000) heads east
    env.place_aircraft(0, 0, route=0, leg=2, xy=(2992.93, 2992.93), psi=math.pi / 4, speed=20.0)
    row = step(env, td, {0: HOLD})["agents", "observation"][0, 0, 0]
    x = y = 2992.93 + 20.0 * math.cos(math.pi / 4)
    assert row[0].item() == pytest.approx(x, abs=1e-3) and row[1].item() == pytest.approx(y, abs=1e-3)
    assert env.leg[0, 0].item() == 3
    assert row[2].item() == pytest.approx(math.atan2(3000.0 - y, 5000.0 - x), abs=1e-5)
    assert row[4].item() == pytest.approx(math.hypot(5000.0 - x, 3000.0 - y) + 2121.3203 + 1500.0, abs=2e-2)


@pytest.mark.parametrize("speed, action, expected", [(35.0, FAST, 36.0), (8.0, SLOW, 7.5), (36.0, FAST, 36.0)])
def test_speed_is_clipped_to_mk30_envelope(speed, action, expected):
    env, td = scripted_env()
    env.place_aircraft(0, 0, route=0, leg=1, xy=(100.0, 100.0), psi=math.pi / 4, speed=speed)
    row = step(env, td, {0: action})["agents", "observation"][0, 0, 0]
    assert row[3].item() == pytest.approx(expected)
    assert row[0].item() == pytest.approx(100.0 + expected * math.cos(math.pi / 4), abs=1e-3)


def test_no_control_flight_follows_the_route_in_wind():
    env = AirspaceEnv(ScenarioConfig(wind_east=3.0, wind_north=2.0, horizon=700, arrival_rate=1 / 400),
                      batch_size=[1], seed=3)
    td = env.rollout(700, NoControlPolicy(), break_when_any_done=False)
    own = td["next", "agents", "observation"][0, :, :, 0]  # [T, N, 6]
    mask = td["next", "agents", "mask"][0]
    xy = own[..., :2][mask]
    # cross-track error: bounded by one step of travel (the overshoot at a fly-over waypoint), and
    # the direct-to guidance pulls the aircraft back onto the route, so the typical error is tiny
    segs = []
    for route in env.config.network.routes:
        segs += list(zip(route.waypoints[:-1], route.waypoints[1:]))
    a = torch.tensor([s[0] for s in segs]); b = torch.tensor([s[1] for s in segs])
    ab = b - a
    t = (((xy[:, None] - a) * ab).sum(-1) / (ab * ab).sum(-1)).clamp(0, 1)
    off = (xy[:, None] - (a + t[..., None] * ab)).norm(dim=-1).min(1).values
    assert off.max() < (20.0 + math.hypot(3.0, 2.0)) * env.config.dt
    assert off.median() < 1.0
    assert td["next", "episode", "completed_flights"][0, -1] >= 1


# ---------------------------------------------------------------- geometry
def test_route_geometry_crossing_and_merge():
    net = ScenarioConfig().network
    a, b = net.routes
    for route in (a, b):
        assert 9_500 < route.length < 10_500
    wp = dict(zip(a.labels, a.waypoints)) | dict(zip(b.labels, b.waypoints))
    # both routes pass WP1 and WP7 and share only the final segment WP7 -> WP8
    assert {"WP1", "WP7", "WP8"} <= set(a.labels) & set(b.labels)
    assert a.labels[-2:] == b.labels[-2:] == ("WP7", "WP8")
    assert set(zip(a.waypoints[:-1], a.waypoints[1:])) & set(zip(b.waypoints[:-1], b.waypoints[1:])) == {
        (wp["WP7"], wp["WP8"])}
    # WP1 is a crossing: the routes arrive from different sides and leave on different sides
    ia, ib = a.labels.index("WP1"), b.labels.index("WP1")
    assert a.waypoints[ia - 1] != b.waypoints[ib - 1] and a.waypoints[ia + 1] != b.waypoints[ib + 1]
    inbound_a = torch.tensor(wp["WP1"]) - torch.tensor(a.waypoints[ia - 1])
    inbound_b = torch.tensor(wp["WP1"]) - torch.tensor(b.waypoints[ib - 1])
    assert abs(torch.dot(inbound_a, inbound_b)) < 1e-6 * inbound_a.norm() * inbound_b.norm()  # right angle
    latlon = net.to_latlon(torch.tensor([[0.0, 0.0], [8000.0, 1500.0]]))
    assert latlon[0].tolist() == pytest.approx(list(net.anchor_latlon))
    assert 0.01 < latlon[1, 0] - latlon[0, 0] < 0.02  # 1.5 km north is ~0.0135 deg


def test_custom_network_is_data():
    net = RouteNetwork(routes=(Route("S", ((0.0, 0.0), (3000.0, 0.0)), ("O", "D")),))
    env = AirspaceEnv(ScenarioConfig(network=net, arrival_rate=1 / 60), batch_size=[2], seed=0)
    check_env_specs(env)
    td = env.rollout(300, NoControlPolicy(), break_when_any_done=False)
    assert td["next", "episode", "completed_flights"][:, -1].sum() > 0


# ---------------------------------------------------------------- traffic
def _spawns(td):
    """(step, route) of every new aircraft: slots that become active, route from the origin."""
    was, now = td["agents", "mask"], td["next", "agents", "mask"]
    new = now & ~was
    b, t, n = new.nonzero(as_tuple=True)
    y0 = td["next", "agents", "observation"][b, t, n, 0, 1]
    return b, t, (y0 > 1500).long()


def test_traffic_headway_and_arrival_rate():
    rate, T, B = 1 / 40, 3000, 8
    env = AirspaceEnv(ScenarioConfig(arrival_rate=rate, horizon=T, n_slots=64), batch_size=[B], seed=7)
    td = env.rollout(T, NoControlPolicy(), break_when_any_done=False)
    b, t, r = _spawns(td)
    for env_i in range(B):
        for route in (0, 1):
            times = t[(b == env_i) & (r == route)].sort().values.double()
            assert (times.diff() >= 30).all()
    count = len(t)
    # renewal process: inter-arrival mean mu = 1/rate, std sigma = mu - 30; Var[N_T] ~ T sigma^2 / mu^3
    mu, sigma = 1 / rate, 1 / rate - 30
    mean = 2 * B * T / mu
    std = math.sqrt(2 * B * T * sigma**2 / mu**3)
    assert abs(count - mean) < 4 * std + 2 * B * 2  # + first-arrival/boundary effects
    assert td["next", "episode", "deferrals"][:, -1].sum() == 0


def test_spawn_deferral_is_counted_when_slots_run_out():
    env = AirspaceEnv(ScenarioConfig(arrival_rate=1 / 30, n_slots=6, max_intruders=5, horizon=400),
                      batch_size=[1], seed=0)
    td = env.rollout(400, NoControlPolicy(), break_when_any_done=False)
    assert td["next", "agents", "mask"].sum(-1).max() == 6
    assert td["next", "episode", "deferrals"][0, -1] > 0


# ---------------------------------------------------------------- observation
def test_observation_nearest_first_within_radius_and_masks():
    env, td = scripted_env()
    own = (2000.0, 2000.0)
    offsets = {1: (300.0, 0.0), 2: (0.0, -120.0), 3: (499.0, 0.0), 4: (0.0, 501.0), 5: (-200.0, 50.0)}
    env.place_aircraft(0, 0, route=0, leg=2, xy=own, psi=0.7, speed=20.0)
    for slot, (dx, dy) in offsets.items():
        env.place_aircraft(0, slot, route=0, leg=2, xy=(own[0] + dx, own[1] + dy), psi=0.1 * slot, speed=10.0 + slot)
    obs, row_mask, dist, _ = env._observe(env.active)
    rows = obs[0, 0]
    expected_order = [2, 5, 1, 3]  # 120, 206, 300, 499 m; slot 4 at 501 m is out of range
    assert row_mask[0, 0].tolist() == [True, True, True, True, True, False]
    for k, slot in enumerate(expected_order, start=1):
        dx, dy = offsets[slot]
        assert rows[k, :2].tolist() == pytest.approx([dx, dy], abs=1e-3)
        assert rows[k, 2].item() == pytest.approx(0.1 * slot) and rows[k, 3].item() == 10.0 + slot
    assert (rows[5] == 0).all()
    assert rows[0, :2].tolist() == list(own)
    assert dist[0, 0].tolist()[:4] == pytest.approx([120.0, math.hypot(200, 50), 300.0, 499.0], abs=1e-3)
    # padded slots: zero observation, all rows masked
    assert (obs[0, 10] == 0).all() and not row_mask[0, 10].any()


# ---------------------------------------------------------------- reward
@pytest.mark.parametrize("d, q", [(99.0, -0.1 + 0.0198 - 1.0), (100.0, -0.1 + 0.02 - 1.0), (101.0, -0.1 + 0.0202),
                                  (499.0, -0.1 + 0.0998), (500.0, 0.0), (501.0, 0.0), (float("inf"), 0.0)])
def test_separation_penalty_q(d, q):
    assert separation_penalty(torch.tensor(d), ScenarioConfig()).item() == pytest.approx(q, abs=1e-7)


def test_control_penalty_g_and_sum():
    cfg = ScenarioConfig()
    assert control_penalty(torch.tensor([-2.57, 0.0, 2.57]), cfg).tolist() == pytest.approx([-0.001, 0.0, -0.001])
    r = reward(torch.tensor([[150.0, 400.0, float("inf")]]), torch.tensor([2.57]), cfg)
    assert r.item() == pytest.approx((-0.1 + 0.03) + (-0.1 + 0.08) - 0.001)


@pytest.mark.parametrize("d", [99.0, 101.0, 499.0, 501.0])
def test_env_reward_on_true_next_state(d):
    env, td = scripted_env()
    psi = math.pi / 4
    env.place_aircraft(0, 0, route=0, leg=1, xy=(500.0, 500.0), psi=psi, speed=20.0)
    env.place_aircraft(0, 1, route=0, leg=1, xy=(500.0 - d / math.sqrt(2), 500.0 + d / math.sqrt(2)), psi=psi, speed=20.0)
    nxt = step(env, td, {0: FAST, 1: FAST})  # both speed up: same displacement, distance kept
    q = separation_penalty(torch.tensor(d), env.config).item()
    assert nxt["agents", "reward"][0, :2, 0].tolist() == pytest.approx([q - 0.001, q - 0.001], abs=1e-5)
    assert (nxt["agents", "reward"][0, 2:] == 0).all()


def test_delay_penalty_by_hand_and_off_by_default():
    """-lambda_delay * dt * max(0, 1 - v / 20): nothing at or above cruise; 0 in the paper's reward."""
    cfg = ScenarioConfig(lambda_delay=0.01)
    assert delay_penalty(torch.tensor([10.0, 15.0, 20.0, 30.0]), cfg).tolist() == pytest.approx([-0.005, -0.0025, 0.0, 0.0])
    d, u, v = torch.tensor([[float("inf")]]), torch.tensor([-2.57]), torch.tensor([15.0])
    assert reward(d, u, cfg, v).item() == pytest.approx(-0.001 - 0.0025)
    assert reward(d, u, ScenarioConfig(), v).item() == reward(d, u, ScenarioConfig()).item() == pytest.approx(-0.001)
    with pytest.raises(ValueError, match="speed="):
        reward(d, u, cfg)
    with pytest.raises(ValueError, match="lambda_delay"):
        ScenarioConfig(lambda_delay=-1.0)


@given(st.lists(st.floats(7.5, 36.0), min_size=1, max_size=50), st.floats(0.0, 1.0))
@settings(max_examples=50, deadline=None)
def test_delay_term_sums_to_the_delay(speeds, weight):
    """Over a flight never faster than cruise the term sums to -lambda_delay x (T - L / v_cruise)."""
    cfg = ScenarioConfig(lambda_delay=weight)
    v = torch.tensor(speeds, dtype=torch.float64).clamp(max=cfg.cruise_speed)
    flight_time, length = cfg.dt * len(speeds), float((v * cfg.dt).sum())
    assert float(delay_penalty(v, cfg).sum()) == pytest.approx(-weight * (flight_time - length / cfg.cruise_speed), abs=1e-9)


def test_env_delay_term_on_the_speed_after_the_step():
    env, td = scripted_env(lambda_delay=0.01)
    env.place_aircraft(0, 0, route=0, leg=1, xy=(500.0, 500.0), psi=math.pi / 4, speed=20.0)
    nxt = step(env, td, {0: SLOW})  # 20 -> 17.43 m/s, no intruder
    assert nxt["agents", "reward"][0, 0, 0].item() == pytest.approx(-0.001 - 0.01 * (1 - 17.43 / 20.0), abs=1e-6)


# ---------------------------------------------------------------- metrics
def test_nmac_encounter_counts_once():
    env, td = scripted_env()
    psi = math.pi / 4
    env.place_aircraft(0, 0, route=0, leg=1, xy=(200.0, 200.0), psi=psi, speed=20.0)
    env.place_aircraft(0, 1, route=0, leg=1, xy=(235.0, 235.0), psi=psi, speed=20.0)  # in trail, 49.5 m
    for _ in range(10):
        td = step(env, td, {})
    ep = td["episode"]
    assert ep["nmac_events"].item() == 1
    assert ep["nmac_time"].item() == 10
    assert ep["los_events"].item() == 1
    assert ep["min_separation"].item() == pytest.approx(49.497, abs=1e-2)
    assert ep["flight_hours"].item() == pytest.approx(2 * 10 * 1.0 / 3600)  # two aircraft, ten 1-s steps


def test_nmac_reentry_counts_again():
    env, td = scripted_env()
    env.place_aircraft(0, 0, route=0, leg=1, xy=(200.0, 200.0), psi=math.pi / 4, speed=20.0)
    env.place_aircraft(0, 1, route=0, leg=1, xy=(263.6, 263.6), psi=math.pi / 4, speed=20.0)  # in trail, 90 m
    td = step(env, td, {})
    env.pos[0, 1] += torch.tensor([50.0, 50.0])  # scripted separation: 160 m
    td = step(env, td, {})
    env.pos[0, 1] -= torch.tensor([50.0, 50.0])
    td = step(env, td, {})
    assert td["episode", "nmac_events"].item() == 2
    assert td["episode", "nmac_time"].item() == 2


def test_no_control_baseline_is_high_density():
    env = AirspaceEnv(batch_size=[8], seed=123)
    td = env.rollout(env.config.horizon, NoControlPolicy(), break_when_any_done=False)
    nmacs = td["next", "episode", "nmac_events"][:, -1]
    assert 3 <= nmacs.mean() <= 25  # the 100-episode figure is in the README (5-20 target)
    assert td["next", "episode", "mean_delay"][:, -1].abs().max() < 1.0  # no control: on schedule


# ---------------------------------------------------------------- determinism and validation
def test_same_seed_same_rollout():
    def run():
        env = AirspaceEnv(ScenarioConfig(wind_random_max=4.0), batch_size=[3], seed=11)
        return env.rollout(200, RandomPolicy(seed=5), break_when_any_done=False)

    a, b = run(), run()
    for key in a.keys(True, True):
        torch.testing.assert_close(a[key], b[key], rtol=0, atol=0, equal_nan=True, msg=str(key))
    c = AirspaceEnv(batch_size=[3], seed=12).rollout(200, RandomPolicy(seed=5), break_when_any_done=False)
    assert not (a["next", "agents", "observation"] == c["next", "agents", "observation"]).all()


@pytest.mark.parametrize(
    "overrides, field",
    [
        (dict(arrival_rate=-0.1), "arrival_rate"),
        (dict(arrival_rate=0.05), "arrival_rate"),  # mean inter-arrival 20 s < 30 s headway
        (dict(arrival_rate=(0.01,)), "arrival_rate"),  # one rate for two routes
        (dict(min_headway=-1.0), "min_headway"),
        (dict(speed_min=40.0), "speed_min"),
        (dict(speed_min=-1.0), "speed_min"),
        (dict(cruise_speed=50.0), "cruise_speed"),
        (dict(max_intruders=0), "max_intruders"),
        (dict(detection_radius=50.0), "detection_radius"),
        (dict(nmac_radius=0.0), "nmac_radius"),
        (dict(n_slots=1), "n_slots"),
        (dict(horizon=0), "horizon"),
        (dict(dt=0.0), "dt"),
        (dict(alpha=-1.0), "alpha"),
        (dict(wind_random_max=-1.0), "wind_random_max"),
        (dict(wind_east=10.0), "wind_random_max"),
        (dict(speed_delta=float("nan")), "speed_delta"),
    ],
)
def test_config_validation_names_the_field(overrides, field):
    with pytest.raises(ValueError, match=f"ScenarioConfig.{field}"):
        ScenarioConfig(**overrides)


@pytest.mark.parametrize("kwargs, match", [(dict(device="tpu9"), "device"), (dict(batch_size=[2, 2]), "batch_size"),
                                           (dict(config={"horizon": 3}), "config")])
def test_env_argument_validation(kwargs, match):
    with pytest.raises(ValueError, match=match):
        AirspaceEnv(**kwargs)


def test_route_validation():
    with pytest.raises(ValueError, match="at least 2 waypoints"):
        Route("X", ((0.0, 0.0),), ("O",))
    with pytest.raises(ValueError, match="zero-length"):
        Route("X", ((0.0, 0.0), (0.0, 0.0)), ("O", "D"))
    with pytest.raises(ValueError, match="anchor_latlon"):
        RouteNetwork(routes=(Route("X", ((0.0, 0.0), (1.0, 0.0)), ("O", "D")),), anchor_latlon=(123.0, 0.0))


# ---------------------------------------------------------------- rendering
def test_render_snapshot_and_route_map(tmp_path):
    from matplotlib.patches import Polygon

    from torchrl_suas.envs.render import render_airspace, route_map

    env = AirspaceEnv(batch_size=[1], seed=0)
    env.rollout(300, NoControlPolicy(), break_when_any_done=False)
    fig = render_airspace(env, 0)
    n_active = int(env.active[0].sum())
    assert n_active > 0
    assert sum(isinstance(p, Polygon) for p in fig.axes[0].patches) == n_active
    labels = [t.get_text() for t in fig.axes[0].texts]
    assert any(" kt\n" in t and t.endswith(" ft") for t in labels) and "WP7" in labels
    fig.savefig(tmp_path / "snap.png")
    fig2 = route_map()
    assert {"WP1", "WP7"} <= {t.get_text() for t in fig2.axes[0].texts}


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 4), st.integers(2, 12), st.integers(1, 6), st.floats(0.0, 1.5), st.integers(0, 2**16))
def test_nearest_within_matches_topk_inside_the_radius(b, n, k, radius, seed):
    """nearest_within = topk on every entry within the radius (the intruders the env observes), inf elsewhere."""
    k = min(k, n)
    gen = torch.Generator().manual_seed(seed)
    pair = torch.rand(b, n, n, generator=gen)
    pair.diagonal(dim1=1, dim2=2).fill_(float("inf"))
    dist, idx = nearest_within(pair, k, radius)
    ref_d, ref_i = pair.topk(k, dim=-1, largest=False, sorted=True)
    inside = ref_d <= radius
    assert torch.equal(dist <= radius, inside)
    assert torch.equal(dist[inside], ref_d[inside]) and torch.equal(idx[inside], ref_i[inside])
    assert torch.isinf(dist[~(pair <= radius).any(-1)]).all()
