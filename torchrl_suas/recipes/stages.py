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

from torchrl_suas.recipes.config import with_added_defaults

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


def completed(folder: Path, spec: dict, schema: type | None = None) -> dict | None:
    """The recorded result if ``folder`` holds a completed stage with this spec, else ``None``.

    With the stage's config ``schema``, a record written before a field existed matches when that
    field is at its default (:func:`~torchrl_suas.recipes.config.with_added_defaults`).
    """
    marker = Path(folder) / MARKER
    if not marker.is_file():
        return None
    try:
        record = json.loads(marker.read_text())
    except json.JSONDecodeError:
        return None
    if record.get("hash") == spec_hash(spec):
        return record
    recorded = record.get("spec")
    if schema is not None and isinstance(recorded, dict):
        filled = {k: v for k, v in with_added_defaults(recorded, schema).items() if k in recorded or k in spec}
        if spec_hash(filled) == spec_hash(spec):
            return record
    return None


class PipelineProgress:
    """One progress display for a whole pipeline: the running stage and an ETA over all stages.

    ``plan`` maps each stage name to its estimated cost (seconds on a 2-core CPU, from the rates in
    the README's performance table). The bar counts estimated seconds of work done; a skipped stage
    leaves the total, so tqdm's ETA is calibrated on the stages that actually ran. Each stage's own bar
    (training: reward, NMAC rate, losses; evaluation: episodes) sits below it with the live metrics.
    """

    def __init__(self, plan: dict[str, float], enabled: bool = True, desc: str = "pipeline"):
        from tqdm.auto import tqdm

        self.plan, self.desc = dict(plan), desc
        self.bar = tqdm(total=round(sum(self.plan.values())), desc=desc, unit="est-s", position=0, leave=True,
                        disable=not enabled, dynamic_ncols=True,
                        bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]{postfix}")
        self.total, self.work_done, self.done_stages = self.bar.total, 0, 0

    def skipped(self, name: str) -> None:
        self.total -= round(self.plan.get(name, 0.0))
        self.bar.total = self.total
        self._count(name, 0.0)

    def started(self, name: str) -> None:
        self.bar.set_description_str(f"{self.desc} [{name}]")
        self.bar.set_postfix_str(f"stage {self.done_stages + 1}/{len(self.plan)}")

    def finished(self, name: str) -> None:
        self._count(name, self.plan.get(name, 0.0))

    def _count(self, name: str, work: float) -> None:
        self.done_stages += 1
        self.work_done += round(work)
        self.bar.update(round(work))
        self.bar.set_postfix_str(f"{self.done_stages}/{len(self.plan)} stages done (last: {name})")

    def close(self) -> None:
        self.bar.close()


def run_stage(name: str, folder: Path, spec: dict, fn: Callable[[], dict], log=print,
              progress: PipelineProgress | None = None, schema: type | None = None) -> dict:
    """Run ``fn`` unless ``folder`` already holds this stage with the same spec (see :func:`completed`
    for ``schema``); returns its record."""
    folder = Path(folder)
    record = completed(folder, spec, schema)
    if record is not None:
        log(f"[{name}] up to date (skipped; {record['wall_s']:.0f} s when it ran)")
        if progress is not None:
            progress.skipped(name)
        return record
    log(f"[{name}] running")
    if progress is not None:
        progress.started(name)
    start = time.perf_counter()
    result = fn()
    record = {"stage": name, "hash": spec_hash(spec), "spec": spec, "result": result,
              "wall_s": time.perf_counter() - start, "finished": time.strftime("%Y-%m-%d %H:%M:%S")}
    write_json_atomic(folder / MARKER, record)
    log(f"[{name}] done in {record['wall_s']:.0f} s")
    if progress is not None:
        progress.finished(name)
    return record
