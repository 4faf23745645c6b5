"""Restartable pipeline stages: a stage is skipped when its outputs exist and match its config hash.

Each stage owns a folder. When it completes, ``<folder>/stage.json`` records the SHA-256 of its
spec (the resolved config that determines its outputs), its result and its wall-clock. Running the
pipeline again skips a stage whose marker matches; a stage with a stale or missing marker runs
again, and training stages resume from their own latest checkpoint, so an interrupted reproduction
loses at most one checkpoint interval.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any, Callable

MARKER = "stage.json"


def spec_hash(spec: dict[str, Any]) -> str:
    """SHA-256 of a JSON-serialisable spec (keys sorted, so the order of fields does not matter)."""
    return hashlib.sha256(json.dumps(spec, sort_keys=True, default=str).encode()).hexdigest()


def write_json_atomic(path: Path, payload: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(payload, f, indent=1, default=str)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def completed(folder: Path, spec: dict) -> dict | None:
    """The recorded result if ``folder`` holds a completed stage with this spec, else ``None``."""
    marker = Path(folder) / MARKER
    if not marker.is_file():
        return None
    try:
        record = json.loads(marker.read_text())
    except json.JSONDecodeError:
        return None
    return record if record.get("hash") == spec_hash(spec) else None


def run_stage(name: str, folder: Path, spec: dict, fn: Callable[[], dict], log=print) -> dict:
    """Run ``fn`` unless ``folder`` already holds this stage with the same spec; returns its record."""
    folder = Path(folder)
    record = completed(folder, spec)
    if record is not None:
        log(f"[{name}] up to date (skipped; {record['wall_s']:.0f} s when it ran)")
        return record
    log(f"[{name}] running")
    start = time.perf_counter()
    result = fn()
    record = {"stage": name, "hash": spec_hash(spec), "spec": spec, "result": result,
              "wall_s": time.perf_counter() - start, "finished": time.strftime("%Y-%m-%d %H:%M:%S")}
    write_json_atomic(folder / MARKER, record)
    log(f"[{name}] done in {record['wall_s']:.0f} s")
    return record
