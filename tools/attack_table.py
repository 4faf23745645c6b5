"""Every attack of the sweeps of several training seeds, cell by cell: which entry does the most harm.

    python tools/attack_table.py docs/results/extended-suite-seeds0-4 [--add FOLDER ...] --r 0.5 0.95 \\
        [--minus first_order@policy_critic random_sign] [--suite first_order@teacher ...]

Reads ``<folder>/seed<k>/eval/episodes.csv`` of every training seed (``headline.per_seed_sweeps``; every
sweep of one attack list, ``headline.sweep_suite``); ``--add FOLDER`` joins the policies of another
folder's sweeps of the same seeds and traffic, as ``headline.py --add`` does. Prints, per R of ``--r`` and action mode, one row
per policy: each attack's NMAC events per episode (the mean over the seeds of each seed's mean, and in
brackets the seeds in which it is that cell's strongest entry), and how many seeds have an attack
outside ``--suite`` (default ``attacks=strongest``) doing more harm than every entry of the suite, with
the largest such excess. ``--minus A B`` adds, per policy, mode and R, the difference A - B seed by
seed: its mean with the 95% bootstrap CI over seeds and the sign-flip p
(:func:`torchrl_suas.analysis.stats.pooled_difference` of one row), e.g. what the critic's gradient adds
to a move to a vertex of the box (``first_order@policy_critic`` against ``random_sign``). Bad input: one
line naming the argument or file, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from headline import _f, per_seed_sweeps, sweep_suite

from torchrl_suas.analysis.stats import pooled_difference
from torchrl_suas.analysis.tables import rows_table
from torchrl_suas.evaluation.suite import SUITES


def seed_attack_means(per_seed: dict) -> dict[tuple, dict[str, dict[int, float]]]:
    """``{(policy, mode, R): {attack: {training seed: mean NMAC events per episode}}}``."""
    sums: dict = {}
    for seed, (rows, _) in per_seed.items():
        for r in rows:
            cell = sums.setdefault((r["policy"], r["action_mode"], round(float(r["R"]), 6)), {})
            total, n = cell.setdefault(r["attack"], {}).get(seed, (0.0, 0))
            cell[r["attack"]][seed] = (total + float(r["nmac_events"]), n + 1)
    return {cell: {a: {s: t / n for s, (t, n) in by_seed.items()} for a, by_seed in per_attack.items()}
            for cell, per_attack in sums.items()}


def _cells(means: dict, rs: list[float]):
    """``(policy, mode, R, {attack: {seed: mean}})`` of every cell at an R of ``rs``, by R, mode, policy."""
    for (policy, mode, r), per_attack in sorted(means.items(), key=lambda kv: (kv[0][2], kv[0][1], kv[0][0])):
        if any(abs(r - x) < 1e-9 for x in rs):
            yield policy, mode, r, per_attack


def attack_rows(means: dict, attacks: list[str], suite: list[str], rs: list[float]) -> list[dict]:
    """One table row per (R, mode, policy) of ``rs``: the cells of the module docstring."""
    out = []
    for policy, mode, r, per_attack in _cells(means, rs):
        seeds = sorted(next(iter(per_attack.values())))
        top = {s: max(attacks, key=lambda a: (per_attack[a][s], -attacks.index(a))) for s in seeds}
        cells = {a: f"{_f(np.mean([per_attack[a][s] for s in seeds]))} ({sum(top[s] == a for s in seeds)})"
                 for a in attacks}
        outside = [a for a in attacks if a not in suite]
        excess = [max(per_attack[a][s] for a in outside) - max(per_attack[a][s] for a in suite)
                  for s in seeds] if outside else []
        beats = [e for e in excess if e > 0]
        out.append({"R": f"{r:g}", "mode": mode, "policy": policy, **cells,
                    "outside the suite > the suite (largest excess)":
                        f"{len(beats)} of {len(seeds)}" + (f" (+{_f(max(beats))})" if beats else "")})
    return out


def minus_rows(means: dict, a: str, b: str, rs: list[float], reps: int) -> list[dict]:
    """Rows ``R, mode, policy, mean of a - b [CI], p, seeds with a > b``."""
    out = []
    for policy, mode, r, per_attack in _cells(means, rs):
        seeds = sorted(per_attack[a])
        x = np.array([[per_attack[a][s] for s in seeds]])
        y = np.array([[per_attack[b][s] for s in seeds]])
        d = pooled_difference(x, y, reps=reps)
        out.append({"R": f"{r:g}", "mode": mode, "policy": policy,
                    "mean [95% CI]": f"{_f(d['mean'])} [{_f(d['lo'])}, {_f(d['hi'])}]", "sign-flip p": _f(d["p"], 3),
                    f"seeds with {a} > {b}": f"{int((x > y).sum())} of {len(seeds)}"})
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", type=Path, help="a folder of seed<k>/eval sweeps")
    parser.add_argument("--add", nargs="*", default=[], type=Path, help="folders of more policies, same traffic")
    parser.add_argument("--r", nargs="+", type=float, default=[0.5, 0.95])
    parser.add_argument("--suite", nargs="+", default=list(SUITES["strongest"]),
                        help="the entries an outside attack is compared with")
    parser.add_argument("--minus", nargs=2, metavar=("A", "B"), help="the difference A - B seed by seed")
    parser.add_argument("--reps", type=int, default=2000)
    args = parser.parse_args(argv)
    if not sorted(args.folder.glob("seed*/eval/episodes.csv")):
        print(f"attack_table.py: {args.folder}: no seed<k>/eval/episodes.csv", file=sys.stderr)
        return 2
    folders = [args.folder, *args.add]
    means = seed_attack_means(per_seed_sweeps(folders))
    attacks = [a for a in sweep_suite(folders) if any(a in per_attack for per_attack in means.values())]
    for name, entries in (("--suite", args.suite), ("--minus", args.minus or [])):
        unknown = [a for a in entries if a not in attacks]
        if unknown:
            print(f"attack_table.py: {name}: {unknown[0]!r} is not an attack of the sweeps ({attacks})", file=sys.stderr)
            return 2
    print("NMAC events per episode, the mean over training seeds of each seed's mean (in brackets: the seeds in which "
          "the entry is the cell's strongest)\n")
    print(rows_table(attack_rows(means, attacks, args.suite, args.r)))
    if args.minus:
        a, b = args.minus
        print(f"\n{a} - {b}, seed by seed\n")
        print(rows_table(minus_rows(means, a, b, args.r, args.reps)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
