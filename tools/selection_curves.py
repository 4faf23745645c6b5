"""Validation curves of ``tools/select_checkpoint.py`` runs: NMAC/episode per checkpoint, 95% CIs.

    python tools/selection_curves.py --out docs/results/warm-d005-selected/fig_validation.png \\
        seed0=/work/runs/sel/wv-seed0 seed1=/work/runs/sel/wv-seed1 ...

One panel per validation R; per run, the strongest attack's mean NMAC events per episode of every
checkpoint (greedy solid, sampled dashed; bands: 95% bootstrap CIs over the validation episodes, from
``<dir>/validation/summary.csv``) and a marker on the chosen checkpoint (the ``chosen`` row of
``<dir>/selection.csv``). Bad input: one line naming the argument or file, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from torchrl_suas.analysis.tables import read_results_csv
from torchrl_suas.evaluation.selection import candidate_iteration, read_selection, selection_folders


def curves(folder: Path) -> dict[tuple[float, str], list[tuple[int, float, float, float]]]:
    """``{(R, mode): [(iteration, mean, ci_lo, ci_hi), ...]}`` of the strongest attack."""
    out: dict = {}
    for row in read_results_csv(folder / "validation" / "summary.csv"):
        if row["attack"] != "strongest":
            continue
        out.setdefault((float(row["R"]), row["action_mode"]), []).append(
            (candidate_iteration(row["policy"]), row["nmac_events_mean"], row["nmac_events_ci_lo"],
             row["nmac_events_ci_hi"]))
    return {k: sorted(v) for k, v in out.items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", help="label=<select_checkpoint.py --out folder>")
    parser.add_argument("--out", required=True, type=Path)
    args = parser.parse_args(argv)
    try:
        runs = selection_folders(args.runs, ("validation/summary.csv", "selection.csv"))
    except ValueError as err:
        print(err, file=sys.stderr)
        return 2

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    data = [(label, curves(folder), read_selection(folder)[1]) for label, folder in runs]
    probs = sorted({r for _, c, _ in data for r, _ in c})
    fig, axes = plt.subplots(1, len(probs), figsize=(6 * len(probs), 4.5), squeeze=False)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, (label, per_cell, chosen) in enumerate(data):
        c = colors[i % len(colors)]
        for ax, r in zip(axes[0], probs):
            for mode, style in (("greedy", "-"), ("sampled", "--")):
                pts = per_cell.get((r, mode), [])
                its = [p[0] for p in pts]
                ax.plot(its, [p[1] for p in pts], style, color=c, label=f"{label} {mode}")
                ax.fill_between(its, [p[2] for p in pts], [p[3] for p in pts], color=c, alpha=0.1)
                ax.plot([p[0] for p in pts if p[0] == chosen], [p[1] for p in pts if p[0] == chosen], "o", color=c)
    for ax, r in zip(axes[0], probs):
        ax.set_title(f"validation, R = {r:g}: NMAC/episode, strongest attack (dot: chosen)", fontsize=10)
        ax.set_xlabel("PPO iteration")
        ax.grid(alpha=0.3)
    axes[0][-1].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    plt.close(fig)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
