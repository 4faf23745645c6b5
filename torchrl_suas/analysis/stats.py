"""Statistics of evaluation episodes across training seeds, with rliable (Agarwal et al., 2021).

The unit of an evaluation is one episode of one trained policy (one training seed). For a cell
(policy, R, action mode, attack) the episodes form a score matrix ``[seeds, episodes]``. Every
interval here is the percentile bootstrap of :func:`stratified_bootstrap`, a two-level (nested)
bootstrap: each replicate resamples the training seeds with replacement, once, and then the episodes
of each drawn seed with replacement. Training runs are the outer unit because every run plays all
of its episodes (each seed on its own traffic), so a run's good or bad luck is shared by all of
them. This is not rliable's ``StratifiedBootstrap``, which redraws the runs independently for every
column (task): for rliable's games, where each task has its own runs, that is right; here it would
average a run's effect over the episode columns and give intervals that ignore most of the spread
across training runs. Point estimates are rliable's metrics. With one training seed it is the plain
bootstrap over episodes, and the CI says nothing about the spread across training runs.

- :func:`interval_estimates`: the IQM and the mean, each with its 95% CI;
- :func:`probability_of_improvement`: ``P(X has fewer events than Y)`` (rliable's
  Mann-Whitney-based estimator on negated scores: ties count one half), with its CI;
- :func:`iqm_ratio`: ``IQM(X) / IQM(Y)`` (issue 13's ratio to the teacher), with its CI;
- :func:`strongest`: per (policy, training seed, R, action mode), the attack of the suite with the
  most NMAC events per episode;
- :func:`seeds_needed`: how many training seeds per procedure a comparison needs, from the spread of
  the per-seed means (a planning figure);
- :func:`pooled_difference`: the mean difference of per-seed means over several matched pairs of
  procedures (e.g. every stage against its control without the KL terms), with the CI of a crossed
  bootstrap over pairs and training seeds and a sign-flip test (:func:`sign_flip_p`).

Bootstraps are seeded (``seed``), so every table is reproducible.
"""

from __future__ import annotations

import math
from statistics import NormalDist
from typing import Iterable, Sequence

import numpy as np

__all__ = ["CELL", "bootstrap_index", "check_unique", "crossed_bootstrap_index", "episode_key", "interval_estimates",
           "iqm_ratio", "pooled_difference", "probability_of_improvement", "score_matrix", "seeds_needed",
           "sign_flip_p", "stratified_bootstrap", "strongest"]

#: The columns that identify one evaluated cell of episodes (besides the training seed).
CELL = ("policy", "R", "action_mode", "attack")


def episode_key(row: dict) -> tuple:
    """What identifies an episode row: (policy, train_seed, R, action_mode, attack, episode)."""
    return (row["policy"], row.get("train_seed"), round(float(row["R"]), 6), row["action_mode"], row["attack"],
            int(row["episode"]))


def check_unique(rows: Iterable[dict]) -> None:
    """Raise ``ValueError`` naming the first :func:`episode_key` that appears twice: merging
    duplicate rows would count one training run twice."""
    seen = set()
    for r in rows:
        key = episode_key(r)
        if key in seen:
            raise ValueError(f"duplicate evaluation rows for policy={key[0]!r} train_seed={key[1]!r} R={key[2]} "
                             f"action_mode={key[3]} attack={key[4]} episode={key[5]}")
        seen.add(key)


def score_matrix(rows: Sequence[dict], metric: str) -> np.ndarray:
    """``[seeds, episodes]`` of ``metric`` for the rows of one cell (each seed's episodes in order).

    Raises:
        ValueError: when the training seeds do not have the same number of episodes.
    """
    per_seed: dict = {}
    for r in sorted(rows, key=lambda r: r["episode"]):
        per_seed.setdefault(r.get("train_seed"), []).append(float(r[metric]))
    lengths = {len(v) for v in per_seed.values()}
    if len(lengths) != 1:
        raise ValueError(f"{metric}: training seeds with different episode counts {sorted(lengths)}")
    return np.array([per_seed[k] for k in per_seed], dtype=np.float64)


def bootstrap_index(seeds: int, episodes: int, reps: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The indices of :func:`stratified_bootstrap`: training seeds ``[reps, seeds]`` drawn with
    replacement, and for each drawn seed its episodes ``[reps, seeds, episodes]`` with replacement."""
    runs = rng.integers(seeds, size=(reps, seeds))
    tasks = rng.integers(episodes, size=(reps, seeds, episodes))
    return runs, tasks


def stratified_bootstrap(matrix: np.ndarray, reps: int, rng: np.random.Generator,
                         index: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """``reps`` resamples ``[reps, seeds, episodes]`` of ``matrix`` (``[seeds, episodes]``), stratified
    by training seed: replicate ``b`` is ``matrix[runs[b, j], tasks[b, j, :]]`` for ``j < seeds``
    (:func:`bootstrap_index`; pass ``index`` to share the draws between paired matrices), vectorised
    over replicates.
    """
    seeds, episodes = matrix.shape
    runs, tasks = bootstrap_index(seeds, episodes, reps, rng) if index is None else index
    return matrix[runs[:, :, None], tasks]


def _percentile_ci(values: np.ndarray, size: float = 0.95) -> tuple[float, float]:
    lo, hi = np.percentile(values, [50 * (1 - size), 50 * (1 + size)])
    return float(lo), float(hi)


def _nanmean(x: np.ndarray, axis=None):
    with np.errstate(invalid="ignore"):
        finite = np.isfinite(x)
        return np.where(finite, x, 0.0).sum(axis=axis) / finite.sum(axis=axis)


def interval_estimates(matrix: np.ndarray, reps: int = 2000, seed: int = 0, iqm: bool = True) -> dict[str, float]:
    """IQM and mean of ``matrix`` (``[seeds, episodes]``) with 95% stratified-bootstrap CIs.

    Returns ``{"iqm", "iqm_lo", "iqm_hi", "mean", "mean_lo", "mean_hi", "seeds", "episodes"}``. The
    IQM is rliable's ``aggregate_iqm`` (the mean of the middle 50% of all scores); the mean skips NaN
    entries (the delay of an episode without a completed flight), and the IQM is NaN when there are
    any (or with ``iqm=False``).
    """
    from rliable import metrics  # rliable (and scipy) are imported on first use: slow to import, not needed to load the package
    from scipy.stats import trim_mean

    matrix = np.asarray(matrix, dtype=np.float64)
    if matrix.ndim != 2 or matrix.size == 0:
        raise ValueError(f"interval_estimates: expected a non-empty [seeds, episodes] matrix, got {matrix.shape}")
    samples = stratified_bootstrap(matrix, reps, np.random.default_rng(seed)).reshape(reps, -1)
    out = {"mean": float(_nanmean(matrix)), "iqm": math.nan, "iqm_lo": math.nan, "iqm_hi": math.nan}
    out["mean_lo"], out["mean_hi"] = _percentile_ci(_nanmean(samples, axis=1))
    if iqm and not np.isnan(matrix).any():
        out["iqm"] = float(metrics.aggregate_iqm(matrix))
        out["iqm_lo"], out["iqm_hi"] = _percentile_ci(trim_mean(samples, 0.25, axis=1))
    out = {k: v if v == v else math.nan for k, v in out.items()}  # one NaN object: rows compare equal
    return {**out, "seeds": matrix.shape[0], "episodes": matrix.shape[1]}


def probability_of_improvement(x: np.ndarray, y: np.ndarray, reps: int = 2000, seed: int = 0) -> dict[str, float]:
    """``P(X < Y)`` for lower-is-better scores (e.g. NMAC events), with its 95% bootstrap CI.

    ``x`` and ``y`` are ``[seeds, episodes]`` matrices over the same episodes (column ``e`` is the same
    traffic for both). Per episode, every training run of X is compared with every run of Y (ties
    count 1/2): rliable's ``probability_of_improvement`` on the negated scores, averaged over
    episodes. The bootstrap is :func:`stratified_bootstrap`'s; with as many seeds on both sides (seed
    ``k`` of X and of Y meet the same traffic) X and Y share its draws, so the pairing is kept.
    """
    from rliable import metrics  # imported on first use, as above

    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != y.shape[1]:
        raise ValueError(f"probability_of_improvement: matrices of shapes {x.shape} and {y.shape} "
                         "(expected [seeds, episodes] over the same episodes)")
    rng = np.random.default_rng(seed)
    index = bootstrap_index(*x.shape, reps, rng)
    bx = stratified_bootstrap(x, reps, rng, index)
    by = stratified_bootstrap(y, reps, rng, index if y.shape == x.shape else None)
    wins = (by[:, None, :, :] > bx[:, :, None, :]) + 0.5 * (by[:, None, :, :] == bx[:, :, None, :])
    lo, hi = _percentile_ci(wins.mean(axis=(1, 2, 3)))
    return {"p": float(metrics.probability_of_improvement(-x, -y)), "p_lo": lo, "p_hi": hi}


def _ratio(num: np.ndarray, den: np.ndarray) -> np.ndarray:
    """``num / den`` elementwise, with ``inf`` for ``x / 0`` (x > 0) and ``nan`` for ``0 / 0``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den > 0, num / np.where(den > 0, den, 1.0), np.where(num > 0, np.inf, np.nan))


def iqm_ratio(x: np.ndarray, y: np.ndarray, reps: int = 2000, seed: int = 0) -> dict[str, float]:
    """``IQM(X) / IQM(Y)``, e.g. a robust policy's NMAC events over its teacher's, with its 95% CI.

    ``x`` and ``y`` are ``[seeds, episodes]`` matrices over the same episodes, as in
    :func:`probability_of_improvement`: with the same shape they share the bootstrap's draws (seed ``k``
    of each meets the same traffic), so each replicate is the ratio of the two IQMs on one resample of
    training seeds and episodes. A zero IQM of ``y`` gives ``inf`` (``nan`` when both are zero); a
    replicate of ``0 / 0`` leaves the CI undefined (``nan``).

    Examples:
        >>> x = np.array([[0.0, 1, 2, 3], [4, 5, 6, 7]])
        >>> r = iqm_ratio(x, 2 * x, reps=200)
        >>> r["ratio"], r["ratio_lo"], r["ratio_hi"]
        (0.5, 0.5, 0.5)
    """
    from scipy.stats import trim_mean  # imported on first use, as above

    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.ndim != 2 or y.ndim != 2 or x.shape[1] != y.shape[1] or np.isnan(x).any() or np.isnan(y).any():
        raise ValueError(f"iqm_ratio: matrices of shapes {x.shape} and {y.shape} (expected finite "
                         "[seeds, episodes] over the same episodes)")
    rng = np.random.default_rng(seed)
    index = bootstrap_index(*x.shape, reps, rng)
    num = trim_mean(stratified_bootstrap(x, reps, rng, index).reshape(reps, -1), 0.25, axis=1)
    den = trim_mean(stratified_bootstrap(y, reps, rng, index if y.shape == x.shape else None).reshape(reps, -1),
                    0.25, axis=1)
    ratios = _ratio(np.append(trim_mean(x.ravel(), 0.25), num), np.append(trim_mean(y.ravel(), 0.25), den))
    ratio, replicates = float(ratios[0]), ratios[1:]
    lo, hi = _percentile_ci(replicates) if not np.isnan(replicates).any() else (math.nan, math.nan)
    return {"ratio": ratio, "ratio_lo": float(lo), "ratio_hi": float(hi)}


def strongest(rows: Sequence[dict], order: Sequence[str], metric: str = "nmac_events") -> dict[tuple, str]:
    """Per (policy, train_seed, R, action_mode): the attack with the largest mean ``metric``.

    Ties go to the earlier entry of ``order`` (the suite's order). At R = 0 no attack acts, so the
    first entry stands for the suite there: picking the largest of equal-in-law estimates would only
    select noise.
    """
    sums: dict = {}
    for r in rows:
        key = (r["policy"], r.get("train_seed"), float(r["R"]), r["action_mode"])
        total, n = sums.setdefault(key, {}).get(r["attack"], (0.0, 0))
        sums[key][r["attack"]] = (total + float(r[metric]), n + 1)
    out = {}
    for key, per_attack in sums.items():
        ranked = [a for a in order if a in per_attack]
        if key[2] == 0.0:
            out[key] = ranked[0]
            continue
        means = {a: per_attack[a][0] / per_attack[a][1] for a in ranked}
        out[key] = max(ranked, key=lambda a: (means[a], -ranked.index(a)))
    return out


def seeds_needed(sd: float, delta: float, alpha: float = 0.05, power: float = 0.8, paired: bool = False) -> int:
    """Training seeds per procedure to tell apart two procedures whose per-seed means differ by ``delta``.

    The two-sided two-sample z-test at level ``alpha`` with the given ``power``, when the per-seed
    means of each procedure have standard deviation ``sd``:
    ``n = 2 (z_{1 - alpha/2} + z_{power})^2 sd^2 / delta^2``, rounded up. It treats the per-seed
    means as normal and ignores the episode noise within a seed, so it is a lower bound for planning,
    not a test. It is at least 2: a spread needs two runs.

    With ``paired=True`` the two procedures share their training seeds (the same teacher, seed and
    evaluation traffic for seed k of each), ``sd`` is the standard deviation of the per-seed
    *differences*, and the paired z-test needs ``n = (z_{1 - alpha/2} + z_{power})^2 sd^2 / delta^2``
    pairs. With uncorrelated seeds (differences spread sqrt(2) times as much as each procedure's
    means) that is the unpaired count; a positive correlation between the procedures' per-seed means
    narrows the differences and lowers it, a negative one raises it.

    Args:
        sd (float): the standard deviation of the per-seed means (e.g. NMAC events per episode).
        delta (float): the difference of means to detect, in the same unit; positive.
        alpha (float): the test's level. Default 0.05.
        power (float): the probability of detecting ``delta``, in [0.5, 1). Default 0.8.
        paired (bool): ``sd`` is the spread of per-seed differences of a paired design. Default False.

    Examples:
        >>> seeds_needed(sd=2.0, delta=1.0)
        63
        >>> seeds_needed(sd=2.0, delta=1.0, paired=True)
        32
    """
    if not (math.isfinite(sd) and sd >= 0 and math.isfinite(delta) and delta > 0 and 0 < alpha < 1
            and 0.5 <= power < 1):
        raise ValueError(f"seeds_needed: sd={sd}, delta={delta}, alpha={alpha}, power={power} "
                         "(expected finite sd >= 0 and delta > 0, alpha in (0, 1), power in [0.5, 1))")
    z = NormalDist().inv_cdf(1 - alpha / 2) + NormalDist().inv_cdf(power)
    return max(2, math.ceil((1 if paired else 2) * (z * sd / delta) ** 2))


def crossed_bootstrap_index(pairs: int, seeds: int, reps: int, rng: np.random.Generator
                            ) -> tuple[np.ndarray, np.ndarray]:
    """The indices of :func:`pooled_difference`'s bootstrap: pairs ``[reps, pairs]`` and training seeds
    ``[reps, seeds]``, each drawn with replacement and independently of the other."""
    return rng.integers(pairs, size=(reps, pairs)), rng.integers(seeds, size=(reps, seeds))


def sign_flip_p(d: np.ndarray, flips: int = 20000, seed: int = 0) -> float:
    """Two-sided p-value of ``mean(d) = 0`` by flipping the sign of each entry of ``d`` (see
    :func:`pooled_difference`): exact over all ``2^n`` patterns for ``n <= 16``, else Monte Carlo."""
    d = np.asarray(d, dtype=np.float64).ravel()
    observed = abs(d.mean())
    if d.size <= 16:
        signs = 1 - 2 * ((np.arange(2 ** d.size)[:, None] >> np.arange(d.size)) & 1)
        return float((np.abs(signs @ d) / d.size >= observed - 1e-12).mean())
    signs = np.random.default_rng(seed).choice([-1.0, 1.0], size=(flips, d.size))
    return float((1 + (np.abs(signs @ d) / d.size >= observed - 1e-12).sum()) / (1 + flips))


def pooled_difference(x: np.ndarray, y: np.ndarray, reps: int = 2000, seed: int = 0, flips: int = 20000
                      ) -> dict[str, float]:
    """The mean of ``x - y`` over every (pair, training seed) cell, with its 95% bootstrap CI.

    ``x`` and ``y`` are ``[pairs, seeds]`` per-seed means (e.g. NMAC events per episode under the
    strongest attack): row ``i`` holds the treated and the control procedure of matched pair ``i``
    (e.g. a phase-2 stage and its control without the KL terms), column ``k`` training seed ``k``.
    Seed ``k`` is one unit across pairs (the same teacher and evaluation traffic in every pair), and
    each pair is a procedure with an effect of its own, so the cells are crossed, not independent.
    Each replicate redraws the pairs and the seeds with replacement, independently, and averages the
    differences of every (drawn pair, drawn seed) cell (:func:`crossed_bootstrap_index`): the
    pigeonhole bootstrap of Owen (2007), which keeps both a seed's and a pair's effect shared by
    their cells. Resampling the cells one by one would treat them as independent and give too narrow
    an interval. The episode noise within a cell is in its mean and so in the spread across cells.

    With few pairs and seeds a percentile bootstrap tends to be too narrow, so ``"p"`` adds a test
    that holds for any number of cells: the two-sided sign-flip randomisation test of the null "in
    every cell the treated and the control run are exchangeable" (the treatment changes nothing, and
    the two runs' training noise is independent given what their cell shares), under which each
    cell's difference is as likely to have either sign, independently of the others. ``p`` is the
    share of sign patterns whose mean is at least as far from 0 as the observed one: all ``2^cells``
    patterns up to 16 cells, else ``flips`` random patterns and the observed one.

    Returns:
        ``{"mean", "lo", "hi"}`` of ``x - y``, ``"p"`` (the sign-flip test), ``"x"`` and ``"y"`` (the
        means of each side), ``"lower"`` (the share of cells with ``x < y``), ``"pairs"`` and ``"seeds"``.

    Examples:
        >>> x = np.array([[1.0, 2.0], [3.0, 4.0]])
        >>> r = pooled_difference(x, x + 1.0, reps=200)
        >>> r["mean"], r["lo"], r["hi"], r["lower"], r["p"]
        (-1.0, -1.0, -1.0, 1.0, 0.125)
    """
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if x.ndim != 2 or x.shape != y.shape or x.size == 0 or not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise ValueError(f"pooled_difference: matrices of shapes {x.shape} and {y.shape} (expected finite "
                         "[pairs, seeds] of the same shape)")
    d = x - y
    rows, cols = crossed_bootstrap_index(*d.shape, reps, np.random.default_rng(seed))
    replicates = d[rows[:, :, None], cols[:, None, :]].mean(axis=(1, 2))
    lo, hi = _percentile_ci(replicates)
    return {"mean": float(d.mean()), "lo": lo, "hi": hi, "p": sign_flip_p(d, flips, seed), "x": float(x.mean()),
            "y": float(y.mean()), "lower": float((d < 0).mean()), "pairs": d.shape[0], "seeds": d.shape[1]}
