"""A run folder's CSV logs (``<run>/logs/<name>/scalars/<group>/<key>.csv``, torchrl's ``CSVLogger``)."""

from __future__ import annotations

from pathlib import Path

__all__ = ["training_log_summary"]


def training_log_summary(run_dir: str | Path, last: int = 5, up_to: float | None = None) -> dict[str, float]:
    """Mean of the last ``last`` logged values of every scalar in a run folder's CSV logs, keyed
    ``<group>/<key>`` as logged, e.g. ``loss/entropy``; with ``up_to``, only the values logged at
    a step (agent-transitions) of at most ``up_to`` (a periodic checkpoint's)."""
    out = {}
    for path in sorted(Path(run_dir).glob("logs/**/scalars/**/*.csv")):
        rows = [line.split(",") for line in path.read_text().splitlines() if line.strip()]
        if up_to is not None:
            rows = [r for r in rows if float(r[0]) <= up_to]
        values = [float(r[1]) for r in rows[-last:] if len(r) > 1]
        if values:
            out[f"{path.parent.name}/{path.stem}"] = sum(values) / len(values)
    return out
