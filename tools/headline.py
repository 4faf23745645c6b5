"""Headline tables of a ``reproduce ... suite=strongest`` run: the strongest attack, greedy and sampled.

    python tools/headline.py <reproduce run folder> [FOLDER ...] [--add FOLDER ...] [--episodes N] [--label tuned] [--robust LABEL] [--vs LABEL ...] [--seeds K ...] [--figure F] [--per-seed] [--power DELTA]

reads each finished seed's ``seed<k>/eval/{episodes,summary}.csv``, pools them with
:func:`~torchrl_suas.analysis.tables.pool_seeds` (what the run writes to ``results_all.csv``: means
and IQMs with 95% nested bootstrap CIs over training seeds, then episodes, so a partial run works
too), and prints (1) NMAC events per episode, delay and completed flights per (policy, R) under the
strongest attack and (2) issue 13's targets for ``robust`` (``--robust LABEL``: another evaluated
policy) with the measured values; ``--per-seed`` adds each training seed's mean NMAC events per
episode under its strongest attack (the ``nmac_events`` column of ``seed<k>/eval/strongest.csv``).
``--add FOLDER`` (repeatable) joins another run's ``seed<k>/eval`` sweeps of the same traffic (same
``eval_seed``, ``episodes`` and ``corruption_probs``; ``evaluate`` seeds a rollout by its place in
that grid, not by the policy) for the seeds the first folder has: its policies the first folder
lacks, e.g. a policy trained later, evaluated alone (so the seeds pooled are the first folder's).
Several run folders pool their training seeds (``headline.py A B``: A's seeds and B's; a seed found
in two is refused), e.g. more training seeds of the same procedures evaluated later; ``--add`` folders
then join every pooled seed. ``--episodes N`` keeps the first N episodes of every cell, to pool sweeps
of different lengths (each seed's strongest attack is then chosen on those episodes, and the
completed-flight fractions, which the sweeps' ``summary.csv`` hold over all their episodes, are left
out); sweeps of different lengths without it are refused.
``--vs LABEL`` (repeatable) adds a reference to the probabilities of improvement. ``--seeds K ...``
pools only those training seeds, e.g. the seeds a reference was trained for: P(improvement) compares
every training run of a policy with every run of the reference, so both must cover the same seeds.
``--power DELTA`` adds, per policy and mode, the spread of the per-seed means at R = 0.95 and the
training seeds per procedure needed to tell apart two procedures with that spread whose means differ
by DELTA NMAC events per episode (:func:`~torchrl_suas.analysis.stats.seeds_needed`), and the same
for ``--robust`` against each reference seed by seed (a paired design: seed k of two procedures shares
its teacher, training seed and traffic), and each policy's IQM ratio to nominal at R = 0.95 with its CI.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import yaml

from torchrl_suas.analysis.figures import figure_strongest
from torchrl_suas.analysis.stats import seeds_needed
from torchrl_suas.analysis.tables import (improvements, pool_seeds, ratios, read_episodes_csv, read_results_csv,
                                          strongest_rows)
from torchrl_suas.evaluation.suite import SUITES, legacy_entry, parse_suite


def _f(x, digits: int = 2) -> str:
    return "n/a" if x in ("", "nan", None) or math.isnan(float(x)) else f"{float(x):.{digits}f}"


def _interval(x: dict, key: str) -> str:
    """``x[key]`` with its 95% CI ``x[key_lo]``, ``x[key_hi]``: ``0.62 [0.45, 0.84]``."""
    return f"{x[key]:.2f} [{x[f'{key}_lo']:.2f}, {x[f'{key}_hi']:.2f}]"


def _seed_files(folders: list[Path], name: str, seeds=None, pooled=()) -> dict[int, list[Path]]:
    """``{training seed: [seed<k>/eval/<name> of each folder that has it]}`` for every sweep the first
    folder and each of ``pooled`` finished (of ``seeds`` only, when given), in seed order; the further
    ``folders`` add their sweeps of those seeds. Exit 2, naming both files, when two of the first folder
    and ``pooled`` hold the same training seed."""
    found = {}
    for root in (folders[0], *pooled):
        for path in sorted(root.glob(f"seed*/eval/{name}")):
            seed = int(path.parent.parent.name[4:])
            if seed in found:
                print(f"{path}: training seed {seed} is also in {found[seed][0]} (pool each seed from one folder)",
                      file=sys.stderr)
                sys.exit(2)
            if seeds is None or seed in seeds:
                found[seed] = [path]
    for folder in folders[1:]:
        for seed, paths in found.items():
            extra = folder / f"seed{seed}" / "eval" / name
            paths += [extra] if extra.is_file() else []
    return dict(sorted(found.items()))


def sweep_entries(config: dict) -> list[str]:
    """The attack entries (``name@target``, in order) of a sweep's ``config.yaml``: ``attacks``, or the
    single entry of the older ``attack`` / ``attack_target`` keys."""
    return [spec.label for spec in parse_suite(config.get("attacks") or legacy_entry(
        config.get("attack", "first_order"), config.get("attack_target", "teacher")))]


def sweep_suite(folders: list[Path], seeds=None, pooled=()) -> list[str]:
    """The entries among which each cell's strongest attack is chosen: the attack entries (``name@target``,
    in the sweeps' order) of every ``seed<k>/eval`` sweep read, as :func:`_seed_files` finds them, then the
    other entries of the strongest suite (no row has them, so they are never chosen; with them a sweep of
    one attack still gets its ``attack="strongest"`` rows from ``pool_seeds``). Exit 2, naming both files,
    when two sweeps list different entries."""
    first, entries = None, None
    for paths in _seed_files(folders, "episodes.csv", seeds, pooled).values():
        for path in paths:
            labels = sweep_entries(yaml.safe_load((path.parent / "config.yaml").read_text()))
            if entries is None:
                first, entries = path.parent / "config.yaml", labels
            elif labels != entries:
                print(f"{path.parent / 'config.yaml'}: attacks = {labels}, but {first} has {entries} "
                      "(pool sweeps of one suite)", file=sys.stderr)
                sys.exit(2)
    entries = entries or []
    return entries + [a for a in SUITES["strongest"] if a not in entries]


#: the sweep settings that fix its traffic and its cells: sweeps joined by ``--add`` must share them
SAME_TRAFFIC = ("eval_seed", "episodes", "corruption_probs", "max_batch", "simulator", "env", "attacks", "action_modes")


def check_same_traffic(paths: list[Path]) -> dict:
    """Exit 2, naming the file and the key, when a joined sweep's ``config.yaml`` differs from the first's;
    returns the first's."""
    first = yaml.safe_load((paths[0].parent / "config.yaml").read_text())
    for path in paths[1:]:
        other = yaml.safe_load((path.parent / "config.yaml").read_text())
        for key in SAME_TRAFFIC:
            if other.get(key) != first.get(key):
                print(f"{path.parent / 'config.yaml'}: {key} = {other.get(key)!r}, but "
                      f"{paths[0].parent / 'config.yaml'} has {first.get(key)!r} (not the same traffic)", file=sys.stderr)
                sys.exit(2)
    return first


def _joined(paths: list[Path], read) -> list[dict]:
    """The rows of ``paths[0]``, then each further file's rows of policies no earlier file has."""
    rows = []
    for path in paths:
        known = {r["policy"] for r in rows}
        rows += [r for r in read(path) if r["policy"] not in known]
    return rows


def per_seed_sweeps(folders: list[Path], seeds=None, pooled=(), episodes: int | None = None) -> dict:
    """``{training seed: (episode rows, summary rows)}`` of every finished ``seed<k>/eval`` sweep (of
    ``seeds`` only, when given; ``pooled``: further folders of other training seeds, as in
    :func:`_seed_files`). With ``episodes``, only the first ``episodes`` of every cell, and no
    ``completed_fraction`` in the summary rows (theirs is over all episodes). Exit 2, naming the file,
    for a sweep shorter than ``episodes``, or without it for sweeps of different lengths."""
    found = _seed_files(folders, "episodes.csv", seeds, pooled)
    lengths = {seed: int(check_same_traffic(paths)["episodes"]) for seed, paths in found.items()}
    configs = {seed: paths[0].parent / "config.yaml" for seed, paths in found.items()}
    first = next(iter(lengths), None)
    for seed, n in lengths.items():
        if episodes is None and n != lengths[first]:
            print(f"{configs[seed]}: episodes = {n}, but {configs[first]} has {lengths[first]} "
                  "(pass --episodes to pool the first episodes of each)", file=sys.stderr)
            sys.exit(2)
        if episodes is not None and n < episodes:
            print(f"{configs[seed]}: episodes = {n}, fewer than --episodes {episodes}", file=sys.stderr)
            sys.exit(2)
    out = {}
    for seed, paths in found.items():
        rows = _joined(paths, read_episodes_csv)
        summary = _joined([p.parent / "summary.csv" for p in paths], read_results_csv)
        if episodes is not None:
            rows = [r for r in rows if r["episode"] < episodes]
            summary = [dict(s, completed_fraction=math.nan) for s in summary]
        out[seed] = (rows, summary)
    return out


def seed_means(folders: list[Path], seeds=None, pooled=(), episodes: int | None = None) -> dict:
    """``{(policy, mode): {R: {training seed: its strongest-attack mean NMAC events per episode}}}``, in
    seed order: ``seed<k>/eval/strongest.csv``, or with ``episodes`` the strongest attack of the first
    ``episodes`` of every cell (:func:`per_seed_sweeps`)."""
    if episodes is None:
        tables = {seed: _joined(paths, read_results_csv)
                  for seed, paths in _seed_files(folders, "strongest.csv", seeds, pooled).items()}
    else:
        suite = sweep_suite(folders, seeds, pooled)
        tables = {seed: strongest_rows([dict(r, train_seed=seed) for r in rows], suite)[0]
                  for seed, (rows, _) in per_seed_sweeps(folders, seeds, pooled, episodes).items()}
    means = {}
    for seed, rows in tables.items():
        for r in rows:
            means.setdefault((r["policy"], r["action_mode"]), {}).setdefault(float(r["R"]), {})[seed] = float(r["nmac_events"])
    return means


def per_seed_table(means: dict, rs=(0.0, 0.35, 0.95)) -> str:
    """Markdown: one row per (policy, mode), one cell per R listing each training seed's strongest-attack
    mean NMAC events per episode, in seed order (``means``: :func:`seed_means`)."""
    lines = ["| policy, mode | " + " | ".join(f"R = {r:g}" for r in rs) + " |", "|---|" + "---|" * len(rs)]
    for (policy, mode), by_r in means.items():
        lines.append(f"| {policy}, {mode} | " + " | ".join(", ".join(f"{v:.2f}" for v in by_r.get(r, {}).values())
                                                          for r in rs) + " |")
    return "\n".join(lines)


def power_table(means: dict, delta: float, r: float = 0.95) -> str:
    """Markdown: per (policy, mode), the standard deviation of the training seeds' strongest-attack means
    at ``r`` (``means``: :func:`seed_means`) and :func:`~torchrl_suas.analysis.stats.seeds_needed` for a
    difference of ``delta``."""
    lines = [f"| policy, mode | seeds | mean | SD across seeds | seeds per procedure for a difference of {delta:g} |",
             "|---|---|---|---|---|"]
    for (policy, mode), by_r in means.items():
        values = np.asarray(list(by_r.get(r, {}).values()), dtype=float)
        values = values[np.isfinite(values)]
        if len(values) >= 2:
            sd = float(values.std(ddof=1))
            lines.append(f"| {policy}, {mode} | {len(values)} | {values.mean():.2f} | {sd:.2f} | {seeds_needed(sd, delta)} |")
    if len(lines) == 2:
        return f"No (policy, mode) has two or more training seeds at R = {r:g}."
    return "\n".join(lines)


def paired_power_table(means: dict, policy: str, references, delta: float, r: float = 0.95) -> str:
    """Markdown: per (reference, mode), the training seeds ``policy`` and the reference share, the mean and
    standard deviation of their per-seed differences of strongest-attack means at ``r`` (``policy``
    minus reference; ``means``: :func:`seed_means`), the correlation of the two across seeds, the pairs
    :func:`~torchrl_suas.analysis.stats.seeds_needed` (``paired=True``) asks for a difference of ``delta``,
    and, to compare, the seeds per procedure of the unpaired test at the two procedures' pooled SD.
    Seed k of two procedures shares its teacher, training seed and evaluation traffic, so the
    comparison can be made seed by seed."""
    lines = [f"| {policy} - reference, mode | pairs | mean difference | SD of differences | correlation "
             f"| pairs for a difference of {delta:g} | unpaired, seeds per procedure |", "|---|---|---|---|---|---|---|"]
    for reference in references:
        for mode in ("greedy", "sampled"):
            mine, theirs = (means.get((p, mode), {}).get(r, {}) for p in (policy, reference))
            shared = [k for k in mine if k in theirs and np.isfinite(mine[k]) and np.isfinite(theirs[k])]
            if reference == policy or len(shared) < 2:
                continue
            a, b = (np.asarray([x[k] for k in shared]) for x in (mine, theirs))
            diff = a - b
            sd = float(diff.std(ddof=1))
            corr = float(np.corrcoef(a, b)[0, 1]) if a.std() > 0 and b.std() > 0 else float("nan")
            pooled = float(np.sqrt((a.var(ddof=1) + b.var(ddof=1)) / 2))
            lines.append(f"| {policy} - {reference}, {mode} | {len(shared)} | {diff.mean():.2f} | {sd:.2f} "
                         f"| {corr:.2f} | {seeds_needed(sd, delta, paired=True)} | {seeds_needed(pooled, delta)} |")
    if len(lines) == 2:
        return f"No reference shares two or more training seeds with {policy} at R = {r:g}."
    return "\n".join(lines)


def ratio_table(episode_rows: list[dict], r: float = 0.95) -> str:
    """Markdown: per policy and mode, IQM NMAC events at ``r`` over nominal's (issue 13's ratio target),
    with its 95% CI (nested bootstrap, the seeds of both drawn together: :func:`~torchrl_suas.analysis.
    stats.iqm_ratio`), from the strongest-attack episode rows."""
    lines = ["| policy | greedy ratio [CI] | sampled ratio [CI] |", "|---|---|---|"]
    found = {(x["policy"], x["action_mode"]): x for x in ratios([e for e in episode_rows if float(e["R"]) == r])}
    for policy in dict.fromkeys(p for p, _ in found):
        cells = [found.get((policy, mode)) for mode in ("greedy", "sampled")]
        lines.append(f"| {policy} | " + " | ".join(
            "n/a" if c is None else _interval(c, "ratio") for c in cells) + " |")
    return "\n".join(lines) if len(lines) > 2 else f"No policy shares its training seeds with nominal at R = {r:g}."


def _pooled(folders: list[Path], policy: str, references=("nominal", "robust", "neither"),
            seeds=None, pooled=(), episodes: int | None = None) -> tuple[dict, dict, list[dict]]:
    """(policy, R, mode) -> the strongest attack's cell pooled over the finished seeds (what the run's
    ``results_all.csv`` holds once every seed is done: the bootstraps are seeded), (reference, R,
    mode) -> P(``policy`` has fewer NMAC events than ``reference``) [CI] under each cell's strongest
    attack, for each of ``references``, and the strongest attack's episode rows."""
    _, cells, rows = pool_seeds(per_seed_sweeps(folders, seeds, pooled, episodes), sweep_suite(folders, seeds, pooled))
    strongest = [r for r in rows if r["attack"] == "strongest"]
    better = {(reference, float(p["R"]), p["action_mode"]): p for reference in references
              if reference != policy for p in improvements(strongest, reference=reference) if p["policy"] == policy}
    cells = {(r["policy"], float(r["R"]), r["action_mode"]): r for r in cells if r["attack"] == "strongest"}
    return cells, better, strongest


def targets(cells: dict, better: dict, robust: str, rs, control: str = "neither") -> list[dict]:
    """Issue 13's targets for ``robust``, from :func:`_pooled`'s ``cells`` and ``better`` (with ``control``
    among its references): one ``{"kind", "target", "R", "mode", "measured", "met"}`` per target and cell
    found, ``kind`` one of ``low_r`` (IQM <= 0.1 and upper CI <= 0.2 at R <= 0.35), ``ratio`` (IQM <=
    1/3 of nominal's at R = 0.95), ``control`` (P(< control) >= 0.75 at R >= 0.5), ``efficiency`` (delay
    <= 60 s and completed >= 0.90 of no control at R = 0; ``met`` None without completed flights) and
    ``decisive`` (greedy and sampled means within each other's CI)."""
    out = []

    def add(kind, target, r, mode, measured, met):
        out.append({"kind": kind, "target": target, "R": r, "mode": mode, "measured": measured, "met": met})

    for mode in ("greedy", "sampled"):
        for r in (0.0, 0.15, 0.35):
            c = cells.get((robust, r, mode))
            if c is not None:
                ok = float(c["nmac_events_iqm"]) <= 0.1 and float(c["nmac_events_iqm_hi"]) <= 0.2
                add("low_r", f"{robust} IQM <= 0.1, upper CI <= 0.2 at R = {r:g}", r, mode,
                    f"{_f(c['nmac_events_iqm'])} [{_f(c['nmac_events_iqm_lo'])}, {_f(c['nmac_events_iqm_hi'])}]", ok)
        rob, nom = cells.get((robust, 0.95, mode)), cells.get(("nominal", 0.95, mode))
        if rob is not None and nom is not None:
            ratio = float(rob["nmac_events_iqm"]) / max(float(nom["nmac_events_iqm"]), 1e-9)
            add("ratio", f"{robust} IQM <= 1/3 of nominal's at R = 0.95", 0.95, mode,
                f"{ratio:.2f} ({_f(rob['nmac_events_iqm'])} / {_f(nom['nmac_events_iqm'])})", ratio <= 1 / 3)
        for r in [r for r in rs if r >= 0.5]:
            imp = better.get((control, r, mode))
            if imp is not None:
                add("control", f"P({robust} < {control}) >= 0.75 at R = {r:g}", r, mode,
                    _interval(imp, "p"), imp["p"] >= 0.75)
        c = cells.get((robust, 0.0, mode))
        if c is not None:
            ok = float(c["mean_delay_mean"]) <= 60 and float(c["completed_fraction"]) >= 0.9
            known = not math.isnan(float(c["completed_fraction"]))
            add("efficiency", "delay <= 60 s and completed >= 0.90 of no control at R = 0", 0.0, mode,
                f"{_f(c['mean_delay_mean'], 0)} s, {_f(c['completed_fraction'])}", ok if known else None)
    for r in rs:
        g, s = cells.get((robust, r, "greedy")), cells.get((robust, r, "sampled"))
        if g is not None and s is not None:
            overlap = float(g["nmac_events_ci_lo"]) <= float(s["nmac_events_mean"]) <= float(g["nmac_events_ci_hi"]) \
                and float(s["nmac_events_ci_lo"]) <= float(g["nmac_events_mean"]) <= float(s["nmac_events_ci_hi"])
            add("decisive", f"decisiveness: greedy and sampled means within each other's CI at R = {r:g}", r, "both",
                f"{_f(g['nmac_events_mean'])} / {_f(s['nmac_events_mean'])}", overlap)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path, nargs="+",
                        help="run folders whose training seeds are pooled (each seed in one of them)")
    parser.add_argument("--add", type=Path, action="append", default=[],
                        help="another run folder of the same traffic whose further policies join the tables")
    parser.add_argument("--vs", action="append", default=[], metavar="LABEL",
                        help="another reference policy for P(--robust has fewer NMAC events than it)")
    parser.add_argument("--label", default="")
    parser.add_argument("--robust", default="robust", help="the policy label the targets are checked for")
    parser.add_argument("--seeds", type=int, nargs="+", metavar="K", help="pool only these training seeds")
    parser.add_argument("--episodes", type=int, metavar="N",
                        help="pool only the first N episodes of every cell (sweeps of different lengths)")
    parser.add_argument("--per-seed", action="store_true", help="also print each training seed's strongest-attack means")
    parser.add_argument("--power", type=float, metavar="DELTA",
                        help="also print, at R = 0.95, the spread of each policy's per-seed means and the training "
                             "seeds per procedure needed to tell apart a difference of DELTA NMAC/episode")
    parser.add_argument("--figure", type=Path,
                        help="also draw safety against R under the strongest attack "
                             "(nominal, robust, --robust, neither, --vs)")
    args = parser.parse_args()
    if args.power is not None and not args.power > 0:
        parser.error(f"--power: {args.power} (expected a difference > 0, in NMAC events per episode)")
    if args.episodes is not None and not args.episodes > 0:
        parser.error(f"--episodes: {args.episodes} (expected a number of episodes > 0)")
    robust = args.robust
    folders, pooled = [args.folder[0], *args.add], args.folder[1:]
    candidates = ("nominal", "robust", "neither", *args.vs)
    cells, better, strongest = _pooled(folders, robust, candidates, args.seeds, pooled, args.episodes)
    if args.figure:
        figure_strongest(list(cells.values()), args.figure,
                         policies=("nominal", "robust", robust, "neither", *args.vs))
    rs = sorted({r for (_, r, _) in cells})
    named = ("nominal", "robust", "neither")
    policies = [p for p in named if any(k[0] == p for k in cells)] + sorted({k[0] for k in cells} - set(named))
    seeds = sorted({int(c["seeds"]) for c in cells.values()})
    print(f"{args.label} strongest attack, {seeds[-1]} training seed(s) per cell\n")
    print("| policy | R | greedy NMAC IQM [CI] | greedy mean [CI] | sampled IQM [CI] | sampled mean [CI] "
          "| delay greedy / sampled (s) | completed / no control, greedy / sampled |")
    print("|---|---|---|---|---|---|---|---|")
    for pol in policies:
        for r in rs:
            g, s = cells.get((pol, r, "greedy")), cells.get((pol, r, "sampled"))
            if g is None or s is None:
                continue
            print(f"| {pol} | {r:g} "
                  f"| {_f(g['nmac_events_iqm'])} [{_f(g['nmac_events_iqm_lo'])}, {_f(g['nmac_events_iqm_hi'])}] "
                  f"| {_f(g['nmac_events_mean'])} [{_f(g['nmac_events_ci_lo'])}, {_f(g['nmac_events_ci_hi'])}] "
                  f"| {_f(s['nmac_events_iqm'])} [{_f(s['nmac_events_iqm_lo'])}, {_f(s['nmac_events_iqm_hi'])}] "
                  f"| {_f(s['nmac_events_mean'])} [{_f(s['nmac_events_ci_lo'])}, {_f(s['nmac_events_ci_hi'])}] "
                  f"| {_f(g['mean_delay_mean'], 0)} / {_f(s['mean_delay_mean'], 0)} "
                  f"| {_f(g['completed_fraction'])} / {_f(s['completed_fraction'])} |")
    means = seed_means(folders, args.seeds, pooled, args.episodes) if args.per_seed or args.power is not None else {}
    if args.per_seed:
        print("\nMean NMAC events per episode under the strongest attack, one value per training seed\n")
        print(per_seed_table(means))
    if args.power is not None:
        print("\nSpread across training runs at R = 0.95 (strongest attack; seeds needed: two-sided test at 0.05 "
              "with power 0.8, stats.seeds_needed)\n")
        print(power_table(means, args.power))
    references = sorted({k[0] for k in better}, key=candidates.index)
    if args.power is not None and references:
        print("\nThe same comparisons seed by seed at R = 0.95 (paired: seed k of each shares its teacher and "
              "traffic; pairs needed: paired two-sided test at 0.05 with power 0.8)\n")
        print(paired_power_table(means, robust, references, args.power))
        print("\nIQM NMAC events at R = 0.95 over nominal's (the ratio target, 1/3) with its 95% CI\n")
        print(ratio_table(strongest))
    if references:
        print(f"\nP({robust} has fewer NMAC events than the reference) [95% CI], strongest attack\n")
        print("| R | mode | " + " | ".join(f"vs {ref}" for ref in references) + " |")
        print("|---|---|" + "---|" * len(references))
        for r in rs:
            for mode in ("greedy", "sampled"):
                found = [better.get((ref, r, mode)) for ref in references]
                print(f"| {r:g} | {mode} | " + " | ".join(
                    "n/a" if p is None else _interval(p, "p") for p in found) + " |")
    print("\n| target (issue 13) | mode | measured | met |\n|---|---|---|---|")
    for t in targets(cells, better, robust, rs):
        print(f"| {t['target']} | {t['mode']} | {t['measured']} | {'n/a' if t['met'] is None else 'yes' if t['met'] else 'no'} |")

if __name__ == "__main__":
    main()
