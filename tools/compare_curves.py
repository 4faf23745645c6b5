"""Learning curves of two or more training runs, per iteration, from their CSV logs (no evaluation).

Plots the logged training reward, NMACs per 1,000 agent-steps, the policy entropy, the value loss,
the explained variance and the training loop's agent-transitions per second against
agent-transitions, and prints, per curve, the mean absolute difference between the first run and
each other run next to the first run's own iteration-to-iteration noise (the mean absolute change
between consecutive iterations): a difference of the order of that noise is "within noise".

    python tools/compare_curves.py --out docs/figures/compute-floor-curves.png \\
        --runs old=/work/runs/old/nominal new=/work/runs/new/nominal
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from training_dynamics import read_scalars  # noqa: E402

CURVES = {
    "train/reward": "training reward per agent-step",
    "train/nmac_per_1k_agent_steps": "NMACs per 1k agent-steps",
    "loss/entropy": "policy entropy (nats)",
    "loss/loss_critic": "value loss",
    "loss/explained_variance": "explained variance",
    "time/agent_transitions_per_s": "agent-transitions / s (loop)",
}


def compare(runs: dict[str, dict], reference: str) -> list[str]:
    """Markdown rows: per curve, the first run's iteration-to-iteration noise and each run's difference."""
    lines = ["| curve | " + f"{reference}: mean abs. change between iterations | "
             + " | ".join(f"mean abs. difference {label} - {reference}" for label in runs if label != reference) + " |",
             "|---|---|" + "---|" * (len(runs) - 1)]
    for key in CURVES:
        ref = [v for _, v in runs[reference].get(key, [])]
        if len(ref) < 2:
            continue
        noise = sum(abs(b - a) for a, b in zip(ref, ref[1:])) / (len(ref) - 1)
        diffs = []
        for label, scalars in runs.items():
            if label == reference:
                continue
            other = [v for _, v in scalars.get(key, [])]
            n = min(len(ref), len(other))
            diffs.append(f"{sum(abs(a - b) for a, b in zip(ref[:n], other[:n])) / max(n, 1):.4g} ({n} iterations)")
        lines.append(f"| {key} | {noise:.4g} | " + " | ".join(diffs) + " |")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", nargs="+", required=True, help="label=run_folder ... (the first is the reference)")
    parser.add_argument("--out", required=True, type=Path, help="the figure (.png)")
    args = parser.parse_args(argv)
    runs = {}
    for item in args.runs:
        label, _, folder = item.partition("=")
        if not folder or not Path(folder).is_dir():
            print(f"--runs: {item!r} is not label=<existing run folder>", file=sys.stderr)
            return 2
        runs[label] = read_scalars(Path(folder))
    fig, axes = plt.subplots(2, 3, figsize=(14, 7))
    for ax, (key, title) in zip(axes.flat, CURVES.items()):
        for label, scalars in runs.items():
            points = scalars.get(key, [])
            ax.plot([s for s, _ in points], [v for _, v in points], label=label, lw=1.2)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("agent-transitions")
    axes.flat[0].legend()
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print("\n".join(compare(runs, next(iter(runs)))))
    print(f"figure: {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
