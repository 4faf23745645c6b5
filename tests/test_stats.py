"""Cross-seed statistics (torchrl_suas.analysis.stats): hand-computed cases and invariants."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from torchrl_suas.analysis.stats import (
    check_unique,
    interval_estimates,
    iqm_ratio,
    pooled_difference,
    probability_of_improvement,
    score_matrix,
    seeds_needed,
    strongest,
)


def test_bootstrap_by_hand():
    """One seed, episodes [0, 2]: a replicate's mean is 0, 1 or 2 with probabilities 1/4, 1/2, 1/4,
    so the 95% percentile interval is [0, 2]; the IQM of 0..7 is mean(2, 3, 4, 5) = 3.5."""
    est = interval_estimates(np.array([[0.0, 2.0]]), reps=4000)
    assert est["mean"] == 1.0 and (est["mean_lo"], est["mean_hi"]) == (0.0, 2.0)
    assert interval_estimates(np.arange(8.0)[None], reps=200)["iqm"] == 3.5
    const = interval_estimates(np.full((3, 5), 4.0), reps=200)
    assert const["mean_lo"] == const["mean_hi"] == const["iqm_lo"] == const["iqm_hi"] == 4.0


def test_probability_of_improvement_by_hand():
    """Fewer is better. X = {1, 2}, Y = {0, 3} on one episode: X < Y in 2 of 4 pairs -> 0.5;
    X = {0, 0}, Y = {0, 1}: pairs (0,0) tie 1/2, (0,1) win: (0.5 + 1 + 0.5 + 1) / 4 = 0.75."""
    assert probability_of_improvement(np.array([[1.0], [2.0]]), np.array([[0.0], [3.0]]), reps=100)["p"] == 0.5
    assert probability_of_improvement(np.array([[0.0], [0.0]]), np.array([[0.0], [1.0]]), reps=100)["p"] == 0.75
    same = probability_of_improvement(np.ones((2, 4)), np.ones((2, 4)), reps=100)
    assert same["p"] == same["p_lo"] == same["p_hi"] == 0.5


def test_a_training_runs_effect_shared_by_its_episodes_widens_the_interval():
    """Two training runs, one with 0 and one with 10 NMACs in each of its 100 episodes: a replicate
    draws the runs (0, 0), (0, 10), (10, 0) or (10, 10), so its mean is 0, 5 or 10 with probabilities
    1/4, 1/2, 1/4, and the 95% interval is [0, 10]. Redrawing the runs per episode column (rliable's
    StratifiedBootstrap) would give about 5 +- 1 and hide that only two runs were seen. P(X < Y)
    against two runs of 5: X's replicate is both runs of 0 (P = 1), both of 10 (0) or one each (1/2)."""
    x = np.repeat([[0.0], [10.0]], 100, axis=1)
    est = interval_estimates(x, reps=4000)
    assert est["mean"] == 5.0 and (est["mean_lo"], est["mean_hi"]) == (0.0, 10.0)
    assert (est["iqm_lo"], est["iqm_hi"]) == (0.0, 10.0)
    p = probability_of_improvement(x, np.full((2, 100), 5.0), reps=4000)
    assert (p["p"], p["p_lo"], p["p_hi"]) == (0.5, 0.0, 1.0)


def test_bootstrap_resamples_seeds_once_and_episodes_within_each():
    """Replicate b is matrix[runs[b, j], tasks[b, j]] row by row (hand-built index), and paired
    matrices share the draws."""
    from torchrl_suas.analysis.stats import bootstrap_index, stratified_bootstrap

    m = np.arange(6.0).reshape(2, 3)  # seed 0: 0 1 2, seed 1: 3 4 5
    runs, tasks = np.array([[1, 1]]), np.array([[[0, 0, 2], [1, 2, 2]]])
    assert stratified_bootstrap(m, 1, np.random.default_rng(0), (runs, tasks)).tolist() == [[[3, 3, 5], [4, 5, 5]]]
    runs, tasks = bootstrap_index(2, 3, 50, np.random.default_rng(1))
    assert runs.shape == (50, 2) and tasks.shape == (50, 2, 3)
    assert ((runs >= 0) & (runs < 2)).all() and ((tasks >= 0) & (tasks < 3)).all()


@settings(max_examples=30, deadline=None)
@given(st.lists(st.integers(0, 6), min_size=2, max_size=12), st.integers(0, 2**31 - 1))
def test_intervals_contain_the_estimate_and_are_seeded(values, seed):
    m = np.array(values, dtype=float).reshape(1, -1)
    a, b = interval_estimates(m, reps=300, seed=seed), interval_estimates(m, reps=300, seed=seed)
    assert a == b
    assert min(values) <= a["mean_lo"] <= a["mean"] + 1e-12 and a["mean"] <= a["mean_hi"] + 1e-12 <= max(values) + 1e-9
    p = probability_of_improvement(m, m[:, ::-1], reps=200, seed=seed)
    assert 0.0 <= p["p_lo"] <= p["p_hi"] <= 1.0


def test_iqm_ratio_by_hand():
    """x = 0..7 in two seeds: IQM = mean(2, 3, 4, 5) = 3.5; against 2x (IQM 7) the ratio is 0.5, and with
    the draws shared every replicate is 0.5; against a reference of another shape (one seed of 7s)
    the draws are independent and the interval is wide. A zero reference gives inf, 0 / 0 nan."""
    x = np.array([[0.0, 1, 2, 3], [4, 5, 6, 7]])
    assert iqm_ratio(x, 2 * x, reps=300) == {"ratio": 0.5, "ratio_lo": 0.5, "ratio_hi": 0.5}
    other = iqm_ratio(x, np.full((1, 4), 7.0), reps=300)
    assert other["ratio"] == 0.5 and other["ratio_lo"] < 0.3 and other["ratio_hi"] > 0.7
    assert iqm_ratio(x, np.zeros_like(x), reps=50)["ratio"] == math.inf
    assert math.isnan(iqm_ratio(np.zeros_like(x), np.zeros_like(x), reps=50)["ratio"])
    with pytest.raises(ValueError, match="iqm_ratio"):
        iqm_ratio(x, np.ones((2, 3)))


def test_seeds_needed_by_hand():
    """n = 2 (z_0.975 + z_0.8)^2 sd^2 / delta^2 with z_0.975 = 1.95996, z_0.8 = 0.84162:
    sd = 2, delta = 1: 2 * 2.80158^2 * 4 = 62.79 -> 63; sd = delta: 15.70 -> 16; power 0.5 (z = 0):
    2 * 1.95996^2 = 7.68 -> 8; no spread still needs two runs."""
    assert seeds_needed(2.0, 1.0) == 63
    assert seeds_needed(1.0, 1.0) == 16
    assert seeds_needed(1.0, 1.0, power=0.5) == 8
    assert seeds_needed(0.0, 1.0) == 2
    # paired, sd of the differences = 2: 2.80158^2 * 4 = 31.40 -> 32; sd = 0.5: 1.96 -> 2
    assert seeds_needed(2.0, 1.0, paired=True) == 32
    assert seeds_needed(0.5, 1.0, paired=True) == 2
    for bad in ({"sd": 1.0, "delta": 0.0}, {"sd": -1.0, "delta": 1.0}, {"sd": float("inf"), "delta": 1.0},
                {"sd": 1.0, "delta": 1.0, "power": 1.0}, {"sd": 1.0, "delta": 1.0, "power": 0.01}):
        with pytest.raises(ValueError, match="seeds_needed"):
            seeds_needed(**bad)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.01, 10.0), st.floats(0.05, 10.0), st.sampled_from([0.5, 2.0, 4.0]))
def test_seeds_needed_depends_on_the_spread_relative_to_the_difference(sd, delta, scale):
    """Only sd / delta matters (scaling by a power of two is exact), and more spread needs more seeds."""
    assert seeds_needed(sd * scale, delta * scale) == seeds_needed(sd, delta)
    assert seeds_needed(2 * sd, delta) >= seeds_needed(sd, delta)


def _row(policy, seed, r, attack, episode, nmac, mode="greedy"):
    return {"policy": policy, "train_seed": seed, "R": r, "action_mode": mode, "attack": attack,
            "episode": episode, "nmac_events": nmac}


def test_pooled_difference_by_hand():
    """Two pairs, two seeds, differences d = [[-1, -3], [1, -1]]: mean -1, 3 of 4 cells lower. A
    replicate with pairs (1, 1) and seeds (0, 0) averages d[1, 0] four times: 1; the crossed bootstrap
    takes every cell of the drawn pairs and seeds, so its replicates are the means of d[rows][:, cols]."""
    from torchrl_suas.analysis.stats import crossed_bootstrap_index

    y = np.array([[4.0, 5.0], [2.0, 6.0]])
    x = y + np.array([[-1.0, -3.0], [1.0, -1.0]])
    r = pooled_difference(x, y, reps=4000, seed=3)
    assert (r["mean"], r["lower"], r["pairs"], r["seeds"]) == (-1.0, 0.75, 2, 2)
    assert (r["x"], r["y"]) == (3.25, 4.25)
    rows, cols = crossed_bootstrap_index(2, 2, 4000, np.random.default_rng(3))
    d = x - y
    replicates = [d[np.ix_(rows[b], cols[b])].mean() for b in range(4000)]
    assert (r["lo"], r["hi"]) == tuple(np.percentile(replicates, [2.5, 97.5]))
    assert r["lo"] == -3.0 and r["hi"] == 1.0  # both extremes are single cells drawn four times
    for bad in ((x, y[:1]), (x[0], y[0]), (x, np.full_like(y, np.nan))):
        with pytest.raises(ValueError, match="pooled_difference"):
            pooled_difference(*bad)


def test_sign_flip_p_by_hand():
    """d = [1, 1]: of the 4 sign patterns, (+, +) and (-, -) reach |mean| >= 1 -> p = 0.5; d = [3, 1, 1]:
    only the two patterns with every sign equal reach 5/3 -> 2/8; d = [1, -1] -> every pattern, p = 1;
    20 equal entries (Monte Carlo): no random pattern of 20 signs is all equal, p = 1 / (1 + flips)."""
    from torchrl_suas.analysis.stats import sign_flip_p

    assert sign_flip_p(np.array([1.0, 1.0])) == 0.5
    assert sign_flip_p(np.array([3.0, 1.0, 1.0])) == 0.25
    assert sign_flip_p(np.array([1.0, -1.0])) == 1.0
    assert sign_flip_p(np.ones(20), flips=999) == 1 / 1000
    assert pooled_difference(np.zeros((2, 2)), np.ones((2, 2)), reps=100)["p"] == 2 / 16


def test_a_seed_shared_by_every_pair_widens_the_pooled_interval():
    """Ten pairs whose difference is 0 on seed 0 and -4 on seed 1 in every pair: the seed's effect is
    shared, so a replicate draws seeds (0, 0), (0, 1) or (1, 1) and the 95% interval is [-4, 0].
    Resampling the 20 cells independently would give about -2 +- 0.9."""
    y = np.full((10, 2), 5.0)
    x = y + np.array([0.0, -4.0])
    r = pooled_difference(x, y, reps=4000)
    assert r["mean"] == -2.0 and (r["lo"], r["hi"]) == (-4.0, 0.0)


def test_strongest_picks_the_most_nmacs():
    rows = [_row("p", 0, 0.5, "a", e, x) for e, x in enumerate([1, 1])]
    rows += [_row("p", 0, 0.5, "b", e, x) for e, x in enumerate([0, 3])]
    rows += [_row("p", 0, 0.5, "c", e, x) for e, x in enumerate([2, 1])]  # ties b: b is earlier
    rows += [_row("p", 0, 0.0, a, 0, x) for a, x in (("a", 0), ("b", 5))]  # R = 0: the first entry
    pick = strongest(rows, ["a", "b", "c"])
    assert pick[("p", 0, 0.5, "greedy")] == "b" and pick[("p", 0, 0.0, "greedy")] == "a"


def test_score_matrix_and_duplicates():
    rows = [_row("p", s, 0.5, "a", e, 10 * s + e) for s in (0, 1) for e in (1, 0)]
    assert score_matrix(rows, "nmac_events").tolist() == [[0, 1], [10, 11]]
    with pytest.raises(ValueError, match="different episode counts"):
        score_matrix(rows[:3], "nmac_events")
    with pytest.raises(ValueError, match="duplicate evaluation rows for policy='p' train_seed=0"):
        check_unique(rows + rows[:1])


def test_pool_seeds_by_hand():
    """Two seeds' sweeps pooled: the strongest attack per seed, the cell means over both seeds'
    episodes, and completed_fraction the mean of the seeds' own fractions."""
    from torchrl_suas.analysis.tables import pool_seeds

    def episodes(a_nmacs, b_nmacs):
        return [dict(_row("p", None, 0.5, a, e, x), min_separation=50.0, completed_flights=20.0, mean_delay=10.0,
                     nmac_time=0.0, los_events=0.0)
                for a, values in (("a", a_nmacs), ("b", b_nmacs)) for e, x in enumerate(values)]

    def summary(fraction):
        return [{"policy": "p", "R": 0.5, "action_mode": "greedy", "attack": a, "completed_fraction": fraction}
                for a in ("a", "b")]

    table, cells, pooled = pool_seeds({0: (episodes([1, 1], [0, 3]), summary(0.8)),
                                       1: (episodes([4, 2], [1, 1]), summary(1.0))}, ["a", "b"])
    assert {(t["train_seed"], t["strongest_attack"], t["nmac_events"]) for t in table} == {(0, "b", 1.5), (1, "a", 3.0)}
    cell = {c["attack"]: c for c in cells}
    assert cell["strongest"]["nmac_events_mean"] == pytest.approx((0 + 3 + 4 + 2) / 4)
    assert cell["a"]["nmac_events_mean"] == pytest.approx(2.0) and cell["a"]["completed_fraction"] == pytest.approx(0.9)
    assert len(pooled) == 8 + 4 and all(r["train_seed"] in (0, 1) for r in pooled)


def test_improvements_pair_the_same_training_seeds():
    """P(improvement) by hand on seeds 0 and 1 (X = {0, 0} against Y = {0, 1} on one episode: 0.75),
    and no value at all against a reference that lacks one of the policy's seeds (each training seed
    is evaluated on its own traffic, so its runs are only comparable over the same seeds)."""
    from torchrl_suas.analysis.tables import improvements

    rows = [_row("x", s, 0.5, "a", 0, 0.0) for s in (0, 1)] + [_row("y", s, 0.5, "a", 0, float(s)) for s in (0, 1)]
    (both,) = improvements(rows, reference="y", reps=100)
    assert (both["policy"], both["p"]) == ("x", 0.75)
    assert improvements(rows + [_row("x", 2, 0.5, "a", 0, 0.0)], reference="y", reps=100) == []


def test_rows_table_writes_the_first_rows_keys_as_columns():
    from torchrl_suas.analysis.tables import rows_table

    rows = [{"run": "a", "x": 1.23456}, {"run": "b", "x": 2}]
    assert rows_table(rows) == "| run | x |\n|---|---|\n| a | 1.23456 |\n| b | 2 |"
    assert rows_table(rows, lambda k, v: v if k == "run" else f"{v:.1f}") == \
        "| run | x |\n|---|---|\n| a | 1.2 |\n| b | 2.0 |"
    assert rows_table([]) == "(no rows)"
