"""``AirspaceParallelEnv``: PettingZoo API tests, agent lifecycle, equality with ``AirspaceEnv``, and the
TorchRL round trip (``PettingZooWrapper`` + shipped policy + GPS spoofing) against ``AirspaceEnv``."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
import torch
from gymnasium.utils.env_checker import data_equivalence
from pettingzoo.test import parallel_api_test, parallel_seed_test
from torchrl.envs import PettingZooWrapper, TransformedEnv
from torchrl.envs.utils import ExplorationType, check_env_specs, set_exploration_type, step_mdp

from torchrl_suas import pretrained
from torchrl_suas.envs import AirspaceEnv, Route, RouteNetwork, ScenarioConfig
from torchrl_suas.envs.keys import ACTION_KEY, CORRUPTED_KEY, INTRUDER_MASK_KEY, MASK_KEY, OBS_KEY, REWARD_KEY
from torchrl_suas.envs.pettingzoo import INFO_KEYS, AirspaceParallelEnv, max_flights, to_torchrl
from torchrl_suas.models.compact import ActiveAgentsPolicy
from torchrl_suas.transforms import airspace_spoof_transform

# A CI-sized scenario: two 1.65 km routes merging at WP1 (about 82 s at cruise), dense traffic
# (headway 8 s + Exp, mean 12 s), 10 slots (so some arrivals are deferred), a 160 s horizon: flights
# spawn, conflict, arrive (terminated) and are cut at the horizon (truncated) within one episode.
NET = RouteNetwork(routes=(
    Route("A", ((0.0, 0.0), (600.0, 600.0), (1400.0, 600.0)), ("ORIG_A", "WP1", "WP8")),
    Route("B", ((0.0, 1200.0), (600.0, 600.0), (1400.0, 600.0)), ("ORIG_B", "WP1", "WP8")),
))
CFG = ScenarioConfig(network=NET, horizon=160, min_headway=8.0, arrival_rate=1.0 / 12.0, n_slots=10)
NO_AGENTS_LEFT = "No agents present but not all possible_agents are terminated or truncated"


def make_env(seed=0, **kwargs):
    return AirspaceParallelEnv(CFG, seed=seed, **kwargs)


def same_metrics(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        (math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k] for k in a)


def pattern(flight, time):
    """A deterministic action per flight and time (exercises the agent <-> slot mapping)."""
    return (flight + time) % 3


def airspace_episode(env: AirspaceEnv, action_fn):
    """One episode of ``env`` with ``action_fn(flight_id [1, N], time)``: (metrics, total reward)."""
    td, total = env.reset(), 0.0
    while True:
        td.set(ACTION_KEY, action_fn(env.flight_id, env.time.long()[:, None]))
        td = env.step(td)
        total += float(td.get(("next", *REWARD_KEY)).sum())
        if td.get(("next", "done")).any():
            break
        td = step_mdp(td)
    return {k: float(v[0]) for k, v in env.episode_metrics().items()}, total


def pz_episode(env: AirspaceParallelEnv, action_fn, seed=None):
    """One episode of the PettingZoo env: (metrics, total reward, summed per-agent info events)."""
    env.reset(seed=seed)
    total, events = 0.0, dict.fromkeys(INFO_KEYS, 0)
    while env.agents:
        t = int(env.core.time[0])
        actions = {a: action_fn(int(a.rsplit("_", 1)[1]), t) for a in env.agents}
        _, rew, _, _, info = env.step(actions)
        total += sum(rew.values())
        for agent_info in info.values():
            for k in INFO_KEYS:
                events[k] += agent_info[k]
    return env.episode_metrics(), total, events


# --------------------------------------------------------------------------- PettingZoo API
def test_parallel_api_test():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        parallel_api_test(make_env(seed=1), num_cycles=1000)
    # the only warning: possible_agents is a bound, so flights never spawned are never "finished"
    assert {str(w.message) for w in caught} <= {NO_AGENTS_LEFT}


def test_parallel_seed_test():
    parallel_seed_test(lambda: make_env(seed=2), num_cycles=500)


def test_same_seed_same_episode_other_seed_other_episode():
    def episode(seed):
        env = make_env(seed=123)  # reset(seed=) overrides the constructor's seed
        steps = [env.reset(seed=seed)]
        for i, agent in enumerate(env.possible_agents):
            env.action_space(agent).seed(i)
        while env.agents:
            steps.append(env.step({a: env.action_space(a).sample() for a in env.agents}))
        return steps

    first = episode(5)
    assert data_equivalence(first, episode(5))
    assert not data_equivalence(first, episode(6))


def test_spaces_and_agent_bound():
    env = make_env()
    assert len(env.possible_agents) == 2 * math.ceil(160 / 8.0) == max_flights(CFG)
    assert max_flights(ScenarioConfig()) == 2 * math.ceil(1000 / 30.0) == 68  # the paper's scenario
    assert env.possible_agents == [f"uas_{k}" for k in range(len(env.possible_agents))]
    a, b = env.possible_agents[:2]
    assert env.observation_space(a) is env.observation_space(a)
    assert env.action_space(a) is env.action_space(a)
    assert env.observation_space(a) is not env.observation_space(b)
    space = env.observation_space(a)
    assert set(space.spaces) == {"observation", "intruder_mask"}
    assert space["observation"].shape == (6, 6) and space["observation"].dtype == np.float32
    assert space["intruder_mask"].n == 6 and env.action_space(a).n == 3
    obs, infos = env.reset(seed=0)
    assert set(obs) == set(infos) == set(env.possible_agents)  # placeholders for TorchRL's wrapper
    assert all(space.contains(o) for o in obs.values())
    assert not any(obs[a]["intruder_mask"].any() for a in env.possible_agents if a not in env.agents)


def test_agent_lifecycle():
    env = make_env(seed=3)
    obs, _ = env.reset()
    assert env.agents and env.agents[0] == "uas_0"
    live, finished, born, slot_of = set(env.agents), set(), list(env.agents), {}
    saw_terminated = saw_truncated = False
    for i, agent in enumerate(env.possible_agents):
        env.action_space(agent).seed(i)
    while env.agents:
        actions = {a: env.action_space(a).sample() for a in env.agents}
        obs, rew, term, trunc, info = env.step(actions)
        assert set(obs) == set(rew) == set(term) == set(trunc) == set(info)  # all five dicts agree
        new = [a for a in obs if a not in live]
        assert not set(obs) & finished and not set(env.agents) & finished  # never comes back
        assert set(obs) >= live  # every live agent reports
        assert all(not term[a] and not trunc[a] and rew[a] == 0.0 for a in new)
        born += sorted(new, key=lambda a: int(a.split("_")[1]))
        ended = {a for a in obs if term[a] or trunc[a]}
        saw_terminated |= any(term.values())
        saw_truncated |= any(trunc.values())
        finished |= ended
        live = set(obs) - ended
        assert set(env.agents) == live
        # each live agent's ownship row is its own aircraft's state (the agent <-> slot mapping)
        for a in env.agents:
            slot = int(np.flatnonzero((env.core.flight_id[0] == int(a.split("_")[1])).numpy()
                                      & env.core.active[0].numpy())[0])
            assert np.allclose(obs[a]["observation"][0, :2], env.core.pos[0, slot].numpy())
            assert slot_of.setdefault(a, slot) == slot
    assert born == [f"uas_{k}" for k in range(len(born))]  # names in arrival order, each once
    assert saw_terminated and saw_truncated and float(env.core.time[0]) >= CFG.horizon
    assert len(born) <= len(env.possible_agents)
    assert len(set(slot_of.values())) < len(slot_of)  # slots were reused, each time by a new agent


def test_step_rejects_bad_calls():
    env = make_env()
    with pytest.raises(RuntimeError, match="reset"):
        env.step({})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action of uas_0"):
        env.step({"uas_0": 3})
    with pytest.raises(ValueError, match="render_mode"):
        make_env(render_mode="human")


def test_render_rgb_array():
    env = make_env(render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert frame.std() > 0
    with pytest.warns(UserWarning, match="render_mode"):
        assert make_env().render() is None


# --------------------------------------------------------------------------- same as AirspaceEnv
@pytest.mark.parametrize("name, action_fn", [("hold", lambda flight, time: flight * 0 + 1), ("pattern", pattern)])
def test_episode_metrics_equal_airspace_env(name, action_fn):
    """Same seed and actions: the same episodes (two in a row: the RNG streams stay aligned)."""
    core, pz = AirspaceEnv(CFG, seed=7), make_env(seed=7)
    for episode in range(2):
        expected, expected_reward = airspace_episode(core, action_fn)
        metrics, reward, events = pz_episode(pz, action_fn)
        assert same_metrics(metrics, expected), (episode, metrics, expected)
        assert reward == pytest.approx(expected_reward, rel=1e-5, abs=1e-6)
        assert events["nmac_events"] == 2 * metrics["nmac_events"]  # each pair reported by both aircraft
    assert expected["nmac_events"] > 0 and expected["completed_flights"] > 0


# --------------------------------------------------------------------------- TorchRL round trip
def test_torchrl_wrapper_default_grouping():
    """The plain wrapper of the issue: one group "uas" with the nested Dict observation."""
    pz = make_env(seed=4)
    env = PettingZooWrapper(pz, use_mask=True, done_on_any=False, categorical_actions=True)
    check_env_specs(env)
    assert list(env.group_map) == ["uas"] and env.group_map["uas"] == pz.possible_agents
    td = env.rollout(1000, auto_reset=False, tensordict=env.reset(seed=4))
    assert td["next", "done"][-1].all() and not td["next", "done"][:-1].any()
    assert float(pz.core.time[0]) >= CFG.horizon
    assert float(td["next", "uas", "info", "nmac_events"].sum()) == 2 * pz.episode_metrics()["nmac_events"]


def test_to_torchrl_gives_the_package_keys():
    pz = make_env(seed=5)
    env = to_torchrl(pz)
    check_env_specs(env)
    n = len(pz.possible_agents)
    spec = env.observation_spec
    assert spec[OBS_KEY].shape == (n, 6, 6) and spec[INTRUDER_MASK_KEY].dtype == torch.bool
    assert spec[MASK_KEY].shape == (n,) and env.full_action_spec[ACTION_KEY].space.n == 3
    td = env.reset(seed=5)
    live = [pz.possible_agents.index(a) for a in pz.agents]
    assert td[MASK_KEY].nonzero().flatten().tolist() == live
    assert td[INTRUDER_MASK_KEY][:, 0].nonzero().flatten().tolist() == live


@pytest.fixture
def one_thread():
    """The policy's small matmuls run faster on one thread than on two contended ones."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(threads)


def test_round_trip_nominal_policy_under_spoofing_is_exact(one_thread):
    """The shipped nominal policy (greedy) through ``to_torchrl`` with ``airspace_spoof_transform`` on
    top, against ``AirspaceEnv`` with the same seed, two episodes in a row: R = 1 (every aircraft
    spoofed on every step by the first-order attack), then R = 0. The attack and the greedy policy are
    deterministic and the traffic comes from the same seeded core, so the per-episode NMAC events (and
    every other metric) are equal exactly. (For 0 < R < 1 or sampled actions the corruption and
    action draws are laid out per agent here and per slot in ``AirspaceEnv``: equal in distribution
    only.)"""
    cfg = dataclasses.replace(CFG, horizon=120)  # 30 possible agents: the wrapper's cost is per agent
    pz = AirspaceParallelEnv(cfg, seed=11)
    wrapped = to_torchrl(pz)
    model = pretrained.load("nominal", wrapped)
    policy = ActiveAgentsPolicy(model.policy)  # reads ("agents", "mask"): the wrapper's live agents
    spoof = airspace_spoof_transform(model.critic, corruption_prob=1.0, seed=0)
    wrapped.append_transform(spoof)
    ref_spoof = airspace_spoof_transform(model.critic, corruption_prob=1.0, seed=0)
    core = TransformedEnv(AirspaceEnv(cfg, seed=11), ref_spoof)
    got, expected = [], []
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = wrapped.reset(seed=11)
        for r in (1.0, 0.0):
            spoof.corruption_prob = ref_spoof.corruption_prob = r
            roll = wrapped.rollout(1000, policy, auto_reset=False, tensordict=td)
            assert roll["next", "done"][-1].all() and not roll["next", "done"][:-1].any()
            corrupted = roll["next", *CORRUPTED_KEY][roll["next", *MASK_KEY]]
            assert corrupted.numel() and bool(corrupted.all() if r == 1.0 else not corrupted.any())
            got.append(pz.episode_metrics())
            ref = core.rollout(1000, policy)
            expected.append({k: float(v[0, -1]) for k, v in ref["next", "episode"].items()})
            td = wrapped.reset()
    assert [m["nmac_events"] for m in got] == [m["nmac_events"] for m in expected]
    assert all(same_metrics(a, b) for a, b in zip(got, expected)), (got, expected)
    assert expected[0]["nmac_events"] > 0
