"""A run folder's CSV logs (``<run>/logs/<name>/scalars/<group>/<key>.csv``, torchrl's ``CSVLogger``)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["training_log_summary"]


def training_log_summary(run_dir: str | Path, last: int = 5) -> dict[str, float]:
    """Mean of the last ``last`` logged values of every scalar in a run folder's CSV logs, keyed
    ``<group>/<key>`` as logged, e.g. ``loss/entropy``."""
    out = {}
    for path in sorted(Path(run_dir).glob("logs/**/scalars/**/*.csv")):
        rows = [line.split(",") for line in path.read_text().splitlines() if line.strip()]
        values = [float(r[1]) for r in rows[-last:] if len(r) > 1]
        if values:
            out[f"{path.parent.name}/{path.stem}"] = sum(values) / len(values)
    return out
