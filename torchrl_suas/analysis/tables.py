"""Per-cell summaries of evaluation episodes, and their CSV / Markdown tables.

A *cell* is one (policy, R, action mode, attack); its episodes may come from several training
seeds. :func:`summarise` gives, per cell, the mean / std / standard error over all its episodes of
every metric of :data:`SUMMARY_METRICS`, and, with ``ci=True``, the IQM and the mean of NMAC events
and the mean minimum separation, delay and completed flights with 95% bootstrap CIs over training
seeds and episodes (:mod:`torchrl_suas.analysis.stats`). :func:`combine_seeds` pools the summaries
of several runs (one training seed each) into one, and ``results.csv`` (:func:`write_results_csv`,
:func:`read_results_csv`) holds such a summary.
"""

from __future__ import annotations

import csv
import math
import numbers
from pathlib import Path

import torch

from torchrl_suas.analysis.stats import (interval_estimates, iqm_ratio, probability_of_improvement, score_matrix,
                                         strongest)

__all__ = ["SUMMARY_METRICS", "TABLE_METRICS", "CI_METRICS", "add_statistics", "ci_table", "combine_seeds",
           "group_by_cell", "group_by_policy_and_r", "improvements", "markdown_table", "read_episodes_csv",
           "pool_seeds", "ratios", "read_results_csv", "results_table", "rows_table", "strongest_rows", "summarise",
           "wide_table", "write_csv", "write_results_csv"]

SUMMARY_METRICS = ("nmac_events", "min_separation", "nmac_time", "los_events", "completed_flights", "mean_delay")
TABLE_METRICS = ("nmac_events", "min_separation", "nmac_time", "completed_flights", "mean_delay")
#: Metrics that get a bootstrap CI of the mean in :func:`summarise` (``nmac_events`` also its IQM).
CI_METRICS = ("nmac_events", "min_separation", "mean_delay", "completed_flights")
_DEFAULT_CELL = {"action_mode": "greedy", "attack": "first_order@teacher"}


def _cell(record: dict) -> tuple:
    return (record["policy"], record["R"], *(record.get(k, v) for k, v in _DEFAULT_CELL.items()))


def group_by_cell(records: list[dict]) -> dict[tuple, list[dict]]:
    """Records by (policy, R, action_mode, attack), in first-seen order."""
    groups: dict[tuple, list[dict]] = {}
    for record in records:
        groups.setdefault(_cell(record), []).append(record)
    return groups


def group_by_policy_and_r(records: list[dict]) -> dict[tuple, list[dict]]:
    groups: dict[tuple, list[dict]] = {}
    for record in records:
        groups.setdefault((record["policy"], record["R"]), []).append(record)
    return groups


def add_statistics(entry: dict, name: str, values: list[float]) -> dict:
    """``<name>_mean``, ``<name>_std`` (population) and ``<name>_sem`` of ``values``, NaNs skipped."""
    x = torch.tensor(values, dtype=torch.float64)
    x = x[torch.isfinite(x)]
    n = x.numel()
    entry[f"{name}_mean"] = float(x.mean()) if n else math.nan
    entry[f"{name}_std"] = float(x.std(unbiased=False)) if n else math.nan
    entry[f"{name}_sem"] = float(x.std() / math.sqrt(n)) if n > 1 else math.nan
    return entry


def summarise(rows: list[dict], ci: bool = False, reps: int = 2000) -> list[dict]:
    """One entry per cell: ``policy, R, action_mode, attack, episodes, seeds`` and the statistics of
    :data:`SUMMARY_METRICS` (NaNs skipped); ``ci=True`` adds ``<m>_ci_lo`` / ``<m>_ci_hi`` (the mean's
    95% CI) for :data:`CI_METRICS` and ``nmac_events_iqm`` with ``nmac_events_iqm_lo`` / ``_hi``."""
    out = []
    for (policy, r, mode, attack), items in group_by_cell(rows).items():
        seeds = {it.get("train_seed") for it in items}
        entry = {"policy": policy, "R": r, "action_mode": mode, "attack": attack, "episodes": len(items),
                 "seeds": len(seeds)}
        for k in SUMMARY_METRICS:
            add_statistics(entry, k, [it[k] for it in items])
        if ci:
            for k in CI_METRICS:
                est = interval_estimates(score_matrix(items, k), reps=reps, iqm=k == "nmac_events")
                entry[f"{k}_ci_lo"], entry[f"{k}_ci_hi"] = est["mean_lo"], est["mean_hi"]
                if k == "nmac_events":
                    entry.update(nmac_events_iqm=est["iqm"], nmac_events_iqm_lo=est["iqm_lo"],
                                 nmac_events_iqm_hi=est["iqm_hi"])
        out.append(entry)
    return out


def combine_seeds(per_seed: list[list[dict]]) -> list[dict]:
    """One summary over seeds: with one seed, the per-episode mean ± std; with several, mean ± std
    across the seeds' means (``seeds`` records how many)."""
    if len(per_seed) == 1:
        return [dict(s, seeds=1) for s in per_seed[0]]
    out = []
    for (policy, r), items in group_by_policy_and_r([s for summary in per_seed for s in summary]).items():
        entry = {"policy": policy, "R": r, "episodes": sum(i["episodes"] for i in items), "seeds": len(items)}
        for k in SUMMARY_METRICS:
            add_statistics(entry, k, [i[f"{k}_mean"] for i in items])
        out.append(entry)
    return out


def strongest_rows(rows: list[dict], order: list[str]) -> tuple[list[dict], list[dict]]:
    """``(strongest.csv rows, the episode rows of each cell's strongest attack relabelled
    attack="strongest")``, per (policy, train_seed, R, action_mode)."""
    pick = strongest(rows, order)
    chosen = [dict(r, attack="strongest", strongest_attack=r["attack"]) for r in rows
              if pick[(r["policy"], r.get("train_seed"), float(r["R"]), r["action_mode"])] == r["attack"]]
    table = []
    for (policy, seed, r, mode), attack in pick.items():
        items = [c for c in chosen if (c["policy"], c.get("train_seed"), float(c["R"]), c["action_mode"]) ==
                 (policy, seed, r, mode)]
        means = {k: sum(c[k] for c in items) / len(items) for k in ("nmac_events", "min_separation", "completed_flights")}
        delays = [c["mean_delay"] for c in items if not math.isnan(c["mean_delay"])]
        table.append({"policy": policy, "train_seed": seed, "R": r, "action_mode": mode, "strongest_attack": attack,
                      **means, "mean_delay": sum(delays) / len(delays) if delays else math.nan,
                      "episodes": len(items)})
    return table, chosen


def pool_seeds(per_seed: dict[int, tuple[list[dict], list[dict]]], suite: list[str]) -> tuple[list[dict], list[dict], list[dict]]:
    """Pool the evaluations of several training seeds (``reproduce``'s ``results_all.csv``).

    Args:
        per_seed: ``{training seed: (episode rows, summary rows)}`` of each seed's sweep (the summary
            rows carry each seed's ``completed_fraction`` against its own no-control flights).
        suite: the sweep's attack entries, in order (ties in :func:`strongest_rows` go to the first).

    Returns ``(strongest.csv rows, cells, episode rows)``: ``cells`` summarises every (policy, R,
    action mode, attack) over all seeds' episodes, plus ``attack="strongest"`` with several
    attacks, with bootstrap CIs (:func:`summarise`) and ``completed_fraction`` the mean of the seeds'
    fractions; the episode rows include the strongest attack's relabelled ones.
    """
    rows, fractions = [], {}
    for seed, (episodes, summary) in per_seed.items():
        rows += [dict(r, train_seed=seed) for r in episodes]
        for s in summary:
            key = (s["policy"], float(s["R"]), s["action_mode"], s["attack"])
            fractions.setdefault(key, []).append(float(s.get("completed_fraction", math.nan)))
    table, chosen = strongest_rows(rows, suite)
    pooled = rows + (chosen if len(suite) > 1 else [])
    cells = summarise(pooled, ci=True)
    for s in cells:
        found = fractions.get((s["policy"], float(s["R"]), s["action_mode"], s["attack"]), [])
        s["completed_fraction"] = sum(found) / len(found) if found else math.nan
    return table, cells, pooled


def _different_runs(rows: list[dict], ref: list[dict]) -> bool:
    """Whether two cells hold different training seeds (a baseline, trained by no seed, pairs with any)."""
    seeds, other = ({r.get("train_seed") for r in x} - {None, ""} for x in (rows, ref))
    return bool(seeds and other and seeds != other)


def _against(rows: list[dict], reference: str, statistic, reps: int) -> list[dict]:
    """``statistic(x, y, reps=reps)`` of each cell's NMAC events ``x`` against ``reference``'s ``y`` (same R,
    mode and attack; episode ``e`` is the same traffic for both). A cell whose training seeds differ from
    the reference's is left out: each seed has its own traffic (a baseline such as ``no_control`` pairs
    with any)."""
    cells = group_by_cell(rows)
    out = []
    for (policy, r, mode, attack), items in cells.items():
        ref = cells.get((reference, r, mode, attack))
        if policy == reference or ref is None or _different_runs(items, ref):
            continue
        x, y = score_matrix(items, "nmac_events"), score_matrix(ref, "nmac_events")
        if x.shape[1] == y.shape[1]:
            out.append({"policy": policy, "reference": reference, "R": r, "action_mode": mode, "attack": attack,
                        **statistic(x, y, reps=reps)})
    return out


def improvements(rows: list[dict], reference: str = "nominal", reps: int = 1000) -> list[dict]:
    """P(policy has fewer NMAC events than ``reference``) with its 95% CI
    (:func:`~.stats.probability_of_improvement`), per cell paired with the reference's."""
    return _against(rows, reference, probability_of_improvement, reps)


def ratios(rows: list[dict], reference: str = "nominal", reps: int = 1000) -> list[dict]:
    """IQM(policy NMAC events) / IQM(``reference``'s) with its 95% CI (:func:`~.stats.iqm_ratio`), per
    cell paired with the reference's, as in :func:`improvements`."""
    return _against(rows, reference, iqm_ratio, reps)


def markdown_table(summary: list[dict], metrics=TABLE_METRICS) -> str:
    """Markdown table, one row per summary entry (policy, R, and action mode / attack when the
    entries have them), each metric as mean ± std over episodes."""
    extra = [k for k in _DEFAULT_CELL if any(k in s for s in summary)]
    lines = ["| policy | R | " + "".join(f"{k} | " for k in extra) + " | ".join(metrics) + " |",
             "|---|---|" + "---|" * (len(extra) + len(metrics))]
    for s in summary:
        cells = [f"{s[f'{m}_mean']:.2f} ± {s[f'{m}_std']:.2f}" for m in metrics]
        lines.append(f"| {s['policy']} | {s['R']:.2f} | " + "".join(f"{s.get(k, '')} | " for k in extra)
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


def rows_table(rows: list[dict], fmt=None) -> str:
    """Markdown table of ``rows`` (dicts with the first row's keys, in its order, as columns); a cell
    is ``fmt(key, value)``, by default ``str(value)``. No rows: ``(no rows)``."""
    if not rows:
        return "(no rows)"
    keys = list(rows[0])
    cell = fmt or (lambda key, value: str(value))
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(cell(k, r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def results_table(summary: list[dict], metrics=TABLE_METRICS) -> str:
    """:func:`markdown_table` sorted by policy, then R."""
    return markdown_table(sorted(summary, key=lambda s: (s["policy"], s["R"])), metrics)


def wide_table(summary: list[dict], metric: str, policies=None, digits: int = 2) -> str:
    """Markdown table of one metric (mean ± std), one row per R and one column per policy."""
    policies = list(policies or dict.fromkeys(s["policy"] for s in summary))
    cells = {(s["policy"], round(s["R"], 6)): s for s in summary}
    grid = sorted({r for _, r in cells})
    lines = ["| R | " + " | ".join(policies) + " |", "|---|" + "---|" * len(policies)]
    for r in grid:
        row = [f"{cells[p, r][f'{metric}_mean']:.{digits}f} ± {cells[p, r][f'{metric}_std']:.{digits}f}"
               if (p, r) in cells else "" for p in policies]
        lines.append(f"| {r:.2f} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def ci_table(cells: list[dict], mode: str, attack: str, fmt, policies=None) -> str:
    """Markdown table, one row per R and one column per policy, of ``fmt(cell)`` for one
    (action mode, attack)."""
    chosen = [s for s in cells if s["action_mode"] == mode and s["attack"] == attack]
    policies = [p for p in (policies or dict.fromkeys(s["policy"] for s in chosen)) if any(s["policy"] == p for s in chosen)]
    by = {(s["policy"], round(s["R"], 6)): s for s in chosen}
    lines = ["| R | " + " | ".join(policies) + " |", "|---|" + "---|" * len(policies)]
    for r in sorted({r for _, r in by}):
        lines.append(f"| {r:.2f} | " + " | ".join(fmt(by[p, r]) if (p, r) in by else "" for p in policies) + " |")
    return "\n".join(lines)


def write_csv(path: Path, rows: list[dict], fieldnames=None) -> None:
    """``rows`` as CSV (columns: ``fieldnames``, default the keys of the first row)."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(fieldnames or rows[0].keys()), extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def read_episodes_csv(path: Path, **override) -> list[dict]:
    """The rows of an ``episodes.csv`` written by ``evaluate`` (numbers as floats, an empty
    ``train_seed`` as None), with the columns of ``override`` set."""
    text = ("policy", "action_mode", "attack")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for row in rows:
        parsed = {k: v if k in text else (None if v == "" else float(v)) for k, v in row.items()}
        parsed["episode"] = int(parsed["episode"])
        if isinstance(parsed.get("train_seed"), numbers.Real):
            parsed["train_seed"] = int(parsed["train_seed"])
        out.append({**parsed, **override})
    return out


def write_results_csv(summary: list[dict], path: Path) -> None:
    """``results.csv``: a (combined) summary sorted by policy, then R."""
    keys = ["policy", "R", "episodes", "seeds"] + [f"{m}_{s}" for m in SUMMARY_METRICS for s in ("mean", "std", "sem")]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(sorted(summary, key=lambda s: (s["policy"], s["R"])))


def read_results_csv(path: Path) -> list[dict]:
    """A ``results.csv`` / ``summary.csv`` / ``strongest.csv`` back as rows (numbers as floats, an empty
    cell as nan; ``policy``, ``action_mode``, ``attack`` and ``strongest_attack`` as written)."""
    text = ("policy", "action_mode", "attack", "strongest_attack")
    with open(path, newline="") as f:
        return [{k: v if k in text else float(v or "nan") for k, v in row.items()} for row in csv.DictReader(f)]
