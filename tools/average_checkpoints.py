"""Average the weights of a training run's last checkpoints (SWA, ``torchrl_suas.models.averaging``).

    python tools/average_checkpoints.py --run /work/runs/wv-seed2 --fraction 0.5 --out /work/runs/swa/wv-seed2.pt

averages the periodic and final checkpoints (``checkpoints/iter_*.pt``, ``checkpoints/final.pt``) whose
iteration is at least ``(1 - fraction)`` of the last one, writes the result to ``--out`` (a checkpoint
that ``evaluate policies=[<out>]`` and ``tools/ship_policy.py`` read) and prints the averaged
iterations and the path. Bad input: one line naming the argument or file, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from torchrl_suas.io.checkpoint import CheckpointError
from torchrl_suas.models.averaging import average_checkpoints, tail_checkpoints

from select_checkpoint import run_candidates


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", required=True, type=Path, help="train/robust run folder with checkpoints/")
    parser.add_argument("--out", required=True, type=Path, help="the averaged checkpoint to write")
    parser.add_argument("--fraction", type=float, default=0.5, help="the tail of the run to average, in (0, 1]")
    args = parser.parse_args(argv)
    if not 0 < args.fraction <= 1:
        print(f"--fraction: must be in (0, 1], got {args.fraction}", file=sys.stderr)
        return 2
    if args.out.exists():
        print(f"--out: {args.out} exists (delete it to average again)", file=sys.stderr)
        return 2
    try:
        tail = tail_checkpoints(run_candidates(args.run), args.fraction)
        out = average_checkpoints([p for _, p in tail], args.out)
    except CheckpointError as err:
        print(f"--run: {err}", file=sys.stderr)
        return 2
    except ValueError as err:
        print(err, file=sys.stderr)
        return 2
    print("averaged iterations:", " ".join(str(i) for i, _ in tail))
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
