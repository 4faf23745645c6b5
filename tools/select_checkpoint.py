"""Select a training run's safest checkpoint on validation traffic (``torchrl_suas.evaluation.selection``).

Evaluates every periodic checkpoint and the final one of a ``train`` / ``robust`` run folder with the
``evaluate`` recipe under an attack suite (``--attacks``, default the strongest-attack suite; the score
takes the strongest of its attacks per cell), greedy and sampled, on the validation traffic
``--eval-seed`` (pick one whose airspaces the test sweep never meets: a sweep meets the seeds
``eval_seed`` to ``eval_seed + len(corruption_probs) * episodes - 1``), then applies the rule of
``torchrl_suas.evaluation.selection``:

    python tools/select_checkpoint.py --run /work/runs/wv-seed2 --teacher nominal_tuned_seed2 \\
        --eval-seed 72000 --episodes 16 --corruption-probs 0 0.95 --out /work/runs/sel/wv-seed2

writes ``<out>/validation/`` (the evaluate run folder; an interrupted one is resumed),
``<out>/selection.csv`` (one row per candidate; ``chosen`` marks the choice) and
``<out>/selection.md``, and prints the chosen checkpoint's path on its last line. ``--set key=value`` passes further ``evaluate`` overrides.
Bad input: one line naming the argument or file, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from torchrl_suas.analysis.tables import read_results_csv
from torchrl_suas.evaluation.selection import candidate_overrides, write_selection
from torchrl_suas.io.checkpoint import CheckpointError, run_checkpoints
from torchrl_suas.recipes import evaluate
from torchrl_suas.runs.config import ConfigError, parse_config


def run_candidates(run: Path) -> list[tuple[int, Path]]:
    """The checkpoints of run folder ``run`` (``run_checkpoints``); a ValueError naming ``--run`` if a
    checkpoint cannot be read or there is none."""
    try:
        found = run_checkpoints(run)
    except CheckpointError as err:
        raise ValueError(f"--run: {err}") from None
    if not found:
        raise ValueError(f"--run: {run} has no checkpoints/iter_*.pt nor checkpoints/final.pt")
    return found


def validation_overrides(found: list[tuple[int, Path]], folder: Path, args) -> list[str]:
    """The ``evaluate`` overrides of the validation sweep of the candidates ``found``."""
    overrides = [*candidate_overrides(found),
                 f"corruption_probs=[{','.join(str(r) for r in args.corruption_probs)}]",
                 f"attacks={args.attacks}", "action_modes=[greedy,sampled]", f"episodes={args.episodes}",
                 f"eval_seed={args.eval_seed}", f"teacher={args.teacher}", f"workers={args.workers}",
                 f"threads={args.threads}", "plot=false", f"progress={str(args.progress).lower()}",
                 f"run_dir={folder}", *args.set]
    partial = (folder / "config.yaml").is_file() and not (folder / "strongest.csv").is_file()
    return overrides + ([f"resume={folder}"] if partial else [])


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
    try:
        found = run_candidates(args.run)
    except ValueError as err:
        print(err, file=sys.stderr)
        return 2
    folder = args.out / "validation"
    if not (folder / "strongest.csv").is_file():
        try:
            cfg = parse_config(evaluate.EvalConfig, validation_overrides(found, folder, args))
        except ConfigError as err:
            print(err, file=sys.stderr)
            return 2
        evaluate.run(cfg)
    try:
        chosen, _, table = write_selection(args.out, args.run, args.eval_seed, found,
                                           read_results_csv(folder / "strongest.csv"), args.max_delay)
    except ValueError as err:
        print(f"{folder / 'strongest.csv'}: {err}: delete {folder} to evaluate them again", file=sys.stderr)
        return 2
    print(table)
    print(chosen["path"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
