"""NMAC events per flight hour beside NMAC events per episode: how much of a policy's gain is exposure.

    python tools/exposure.py FOLDER [FOLDER ...] [--add FOLDER ...] [--reference nominal] [--r 0.95] [--episodes N]

A policy that flies faster than its teacher spends fewer aircraft-hours in the air on the same
traffic, and so may meet fewer conflicts per episode for that reason alone. This reads the
``seed<k>/eval`` sweeps (``tools/headline.py``'s folders: positional folders pool their training
seeds, ``--add`` joins further policies on the same traffic), takes each (policy, training seed, R,
mode)'s strongest attack by NMAC events per episode (as every headline table does), and prints per
policy and mode at ``--r``: the mean airborne aircraft-hours per episode (``flight_hours``, an
``episode`` metric of the env), the NMAC events per episode and per flight hour, and the IQM ratio of
each to ``--reference``'s with its 95% CI (nested bootstrap over training seeds, then episodes:
:func:`~torchrl_suas.analysis.stats.iqm_ratio`). The per-flight-hour rate of an episode is its NMAC
events over its aircraft-hours. Sweeps made before the env counted ``flight_hours`` are refused (exit
2, naming the training seed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from headline import _interval, per_seed_sweeps, sweep_suite

from torchrl_suas.analysis.stats import iqm_ratio, score_matrix
from torchrl_suas.analysis.tables import strongest_rows

RATE = "nmac_per_flight_hour"


def strongest_cells(per_seed: dict, r: float, suite: list[str]) -> dict[tuple, list[dict]]:
    """``{(policy, mode): episode rows of the strongest attack at R = r, every training seed}``, each row with
    its :data:`RATE` (NMAC events / ``flight_hours``; 0 for an episode in which nothing flew)."""
    rows = [dict(row, train_seed=seed) for seed, (episodes, _) in per_seed.items() for row in episodes]
    _, chosen = strongest_rows(rows, suite)
    cells: dict[tuple, list[dict]] = {}
    for row in chosen:
        if abs(float(row["R"]) - r) < 1e-9:
            cells.setdefault((row["policy"], row["action_mode"]), []).append(
                dict(row, **{RATE: row["nmac_events"] / row["flight_hours"] if row["flight_hours"] > 0 else 0.0}))
    return cells


def exposure_table(cells: dict[tuple, list[dict]], reference: str, r: float, reps: int = 2000) -> str:
    """Markdown: per (policy, mode), flight hours, NMAC events per episode and per flight hour (means), and
    each IQM ratio to ``reference``'s cell of the same mode (same training seeds and episodes)."""
    lines = [f"R = {r:g}, strongest attack; ratios: IQM over IQM of {reference} [95% CI]\n",
             "| policy | mode | seeds | flight hours per episode | NMAC/episode | NMAC per flight hour "
             "| ratio, per episode | ratio, per flight hour |", "|---|---|---|---|---|---|---|---|"]
    metrics = ("flight_hours", "nmac_events", RATE)
    matrices = {cell: {k: score_matrix(rows, k) for k in metrics} for cell, rows in cells.items()}
    for (policy, mode), mine in sorted(matrices.items()):
        ratio = ["-", "-"]
        ref = matrices.get((reference, mode))
        if policy != reference and ref is not None and ref[RATE].shape == mine[RATE].shape:
            ratio = [_interval(iqm_ratio(mine[k], ref[k], reps=reps), "ratio") for k in ("nmac_events", RATE)]
        hours, nmac, rate = (mine[k] for k in metrics)
        lines.append(f"| {policy} | {mode} | {hours.shape[0]} | {hours.mean():.2f} | {nmac.mean():.2f} | "
                     f"{rate.mean():.2f} | {ratio[0]} | {ratio[1]} |")
    return "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", nargs="+", type=Path, help="run folders whose training seeds are pooled")
    parser.add_argument("--add", action="append", type=Path, default=[],
                        help="another run folder of the same traffic whose further policies join")
    parser.add_argument("--reference", default="nominal", help="the policy of the ratios (default: nominal)")
    parser.add_argument("--r", type=float, default=0.95, help="the corruption rate (default 0.95)")
    parser.add_argument("--episodes", type=int, help="pool only the first N episodes of every cell")
    args = parser.parse_args(argv)
    per_seed = per_seed_sweeps([args.folder[0], *args.add], pooled=args.folder[1:], episodes=args.episodes)
    for seed, (rows, _) in per_seed.items():
        if any("flight_hours" not in row for row in rows):
            print(f"training seed {seed}: its episodes.csv has no flight_hours column (a sweep older than the "
                  "metric; evaluate again)", file=sys.stderr)
            sys.exit(2)
    cells = strongest_cells(per_seed, args.r, sweep_suite([args.folder[0], *args.add], pooled=args.folder[1:]))
    if not cells:
        print(f"--r: no episodes at R = {args.r:g}", file=sys.stderr)
        sys.exit(2)
    print(exposure_table(cells, args.reference, args.r))


if __name__ == "__main__":
    main()
