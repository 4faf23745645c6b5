"""Keep what evaluation needs of a training checkpoint: the weights, the config and the counters.

    python tools/strip_checkpoint.py <checkpoint or run folder> <out.pt>

Drops the optimiser, value-norm, RNG and hook states (a third of the size of a final checkpoint), so
that a learned adversary's director can be committed beside the sweeps it was evaluated in and
passed to ``evaluate adversaries=[<out.pt>]`` (which reads the director's ``victim`` from the config).
The output is no longer resumable.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from torchrl_suas.io.checkpoint import load_checkpoint, resolve_checkpoint, save_checkpoint

KEPT = ("model", "config", "counters")


def _fail(message: str) -> None:
    print(f"strip_checkpoint.py: {message}", file=sys.stderr)
    raise SystemExit(2)


def strip(source: str | Path, out: str | Path) -> Path:
    """Write ``out`` with the kept entries of ``source``'s checkpoint; exit 2 naming the file otherwise."""
    path = resolve_checkpoint(str(source))
    if path is None:
        _fail(f"{source}: not a checkpoint file or run folder")
    if Path(out).exists():
        _fail(f"{out}: exists (the output is a new file)")
    payload = load_checkpoint(path)
    save_checkpoint(Path(out), {k: payload["state"][k] for k in KEPT if k in payload["state"]},
                    metadata=payload["metadata"])
    return Path(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("out")
    args = parser.parse_args()
    print(strip(args.checkpoint, args.out))


if __name__ == "__main__":
    main()
