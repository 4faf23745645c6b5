"""Apply the selection rule again to fewer of a run's checkpoints, from a finished validation sweep.

    python tools/reselect_checkpoint.py --from docs/results/warm-d005-x2-sel-seeds5-9/selection/wx2/seed5 \\
        --every 20 --out /work/runs/sel9/wx2-seed5

``--from`` is a ``tools/select_checkpoint.py --out`` folder (``selection.csv``, ``selection.md`` and
``validation/strongest.csv``). The candidates kept are the checkpoints whose iteration is a multiple
of ``--every`` and the run's last one (as a run with ``checkpoint_every`` = ``--every`` would have
written them); the rule of ``torchrl_suas.evaluation.selection`` picks among them from the same
validation rows, which do not depend on which other checkpoints the sweep held (each candidate meets
the same airspaces). That separates the number of candidates from the training budget: a 2x run's
checkpoints every 20 iterations are as many as a 1x run's every 10. Writes ``<out>/selection.csv``
and ``<out>/selection.md`` (the rows ``select_checkpoint.py`` writes, for the kept candidates) and
prints the chosen checkpoint's path on its last line. Bad input: one line naming the argument or
file, exit 2, before ``--out`` is made.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

from torchrl_suas.analysis.tables import read_results_csv
from torchrl_suas.evaluation.selection import candidate_iteration, validation_scores, write_selection


def _fail(message: str) -> None:
    print(f"reselect_checkpoint.py: {message}", file=sys.stderr)
    sys.exit(2)


def kept(iterations: list[int], every: int) -> list[int]:
    """The iterations that a run checkpointing every ``every`` iterations would have: the multiples
    of ``every`` and the last one.

    Examples:
        >>> kept([10, 20, 30, 40, 50, 57], 20)
        [20, 40, 57]
    """
    return [i for i in iterations if i % every == 0 or i == iterations[-1]]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--from", dest="source", required=True, type=Path,
                        help="a select_checkpoint.py --out folder")
    parser.add_argument("--every", required=True, type=int, help="keep the checkpoints at multiples of this")
    parser.add_argument("--out", required=True, type=Path)
    parser.add_argument("--max-delay", type=float, default=60.0)
    args = parser.parse_args(argv)
    if args.every < 1:
        _fail(f"--every: must be >= 1, got {args.every}")
    for name in ("selection.csv", "selection.md", "validation/strongest.csv"):
        if not (args.source / name).is_file():
            _fail(f"--from: no {args.source / name} (a select_checkpoint.py --out folder)")
    if args.out.exists() and any(args.out.iterdir()):
        _fail(f"--out: {args.out} exists and is not empty")
    with (args.source / "selection.csv").open(newline="") as f:
        found = [(int(row["iteration"]), Path(row["path"])) for row in csv.DictReader(f)]
    header = dict(line.split(": ", 1) for line in (args.source / "selection.md").read_text().splitlines()[:2]
                  if ": " in line)
    if not found or set(header) != {"run", "eval_seed"}:
        _fail(f"--from: {args.source / 'selection.md'} does not start with run: and eval_seed: lines")
    keep = set(kept([i for i, _ in found], args.every))
    rows = [row for row in read_results_csv(args.source / "validation" / "strongest.csv")
            if candidate_iteration(str(row["policy"])) in keep]
    try:
        swept = [row["iteration"] for row in validation_scores(rows)]
    except ValueError as err:
        _fail(f"--from: {args.source / 'validation' / 'strongest.csv'}: {err}")
    if swept != sorted(keep):
        _fail(f"--from: the validation sweep has iterations {swept} of the kept {sorted(keep)}")
    args.out.mkdir(parents=True, exist_ok=True)
    chosen, _ = write_selection(args.out, header["run"], int(header["eval_seed"]),
                                [(i, p) for i, p in found if i in keep], rows, args.max_delay)
    print(chosen["path"])
    return 0


if __name__ == "__main__":
    sys.exit(main())
