"""Select a training run's safest checkpoint on validation traffic (``torchrl_suas.evaluation.selection``).

Evaluates every periodic checkpoint and the final one of a ``train`` / ``robust`` run folder with the
``evaluate`` recipe under an attack suite (``--attacks``, default the strongest-attack suite; the score
takes the strongest of its attacks per cell), greedy and sampled, on the validation traffic
``--eval-seed`` (pick one whose airspaces the test sweep never meets: a sweep meets the seeds
``eval_seed`` to ``eval_seed + len(corruption_probs) * episodes - 1``), then applies the rule of
``torchrl_suas.evaluation.selection``:

    python tools/select_checkpoint.py --run /work/runs/wv-seed2 --teacher nominal_tuned_seed2 \\
        --eval-seed 72000 --episodes 16 --corruption-probs 0 0.95 --out /work/runs/sel/wv-seed2

It runs the selection stage of ``reproduce`` (``torchrl_suas.experiments.pipeline.selection_stage``)
on one run: it writes ``<out>/validation/`` (the evaluate run folder: an interrupted sweep is resumed,
a finished one of the same checkpoints and config is reused, one of other checkpoints is swept
again), ``<out>/selection.csv`` (one row per candidate; ``chosen`` marks the choice) and
``<out>/selection.md``, and prints the chosen checkpoint's path on its last line. ``--set key=value``
passes further ``evaluate`` overrides. Bad input: one line naming the argument or file, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from torchrl_suas.experiments.pipeline import selection_stage
from torchrl_suas.io.checkpoint import CheckpointError, run_checkpoints
from torchrl_suas.runs.config import ConfigError


def run_candidates(run: Path) -> list[tuple[int, Path]]:
    """The checkpoints of run folder ``run`` (``run_checkpoints``); a ValueError naming ``--run`` if a
    checkpoint cannot be read or there is none."""
    try:
        return run_checkpoints(run, required=True)
    except CheckpointError as err:
        raise ValueError(f"--run: {err}") from None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", required=True, type=Path, help="train/robust run folder with checkpoints/")
    parser.add_argument("--teacher", required=True, help="the teacher of the suite's first_order@teacher attack")
    parser.add_argument("--eval-seed", required=True, type=int, help="validation traffic (disjoint from the test's)")
    parser.add_argument("--out", required=True, type=Path)
    parser.add_argument("--episodes", type=int, default=16)
    parser.add_argument("--corruption-probs", nargs="+", type=float, default=[0.0, 0.95])
    parser.add_argument("--attacks", default="strongest",
                        help="the validation suite (an evaluate attacks= value); the score takes the strongest of it")
    parser.add_argument("--max-delay", type=float, default=60.0)
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--progress", action="store_true")
    parser.add_argument("--set", nargs="*", default=[], help="further evaluate overrides key=value")
    args = parser.parse_args(argv)
    sweep = {"episodes": args.episodes, "corruption_probs": args.corruption_probs, "attacks": args.attacks,
             "action_modes": ["greedy", "sampled"], "plot": False}
    common = {"eval_seed": args.eval_seed, "workers": args.workers, "threads": args.threads,
              "progress": args.progress, **dict(item.partition("=")[::2] for item in args.set)}
    try:
        record = selection_stage("select", args.out, args.run, args.teacher, sweep, common, args.max_delay,
                                 log=lambda msg: print(msg, file=sys.stderr))
    except CheckpointError as err:
        print(f"--run: {err}", file=sys.stderr)
        return 2
    except ConfigError as err:
        print(err, file=sys.stderr)
        return 2
    print((args.out / "selection.md").read_text())
    print(record["result"]["checkpoint"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
