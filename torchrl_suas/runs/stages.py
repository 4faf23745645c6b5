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

from tqdm.auto import tqdm

from torchrl_suas.runs.config import with_added_defaults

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


#: Spec keys naming checkpoint files a stage consumes: fingerprinted by content, not by path, so a
#: moved or renamed reproduce folder does not retrain anything.
CHECKPOINT_KEYS = ("teacher", "policies")
_DIGESTS: dict[tuple, str] = {}


def file_digest(path: str | os.PathLike) -> str:
    """``sha256:<hex>`` of a file's bytes (cached per path, size and modification time)."""
    stat = os.stat(path)
    key = (str(Path(path).resolve()), stat.st_size, stat.st_mtime_ns)
    if key not in _DIGESTS:
        digest = hashlib.sha256()
        with open(path, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                digest.update(block)
        _DIGESTS[key] = f"sha256:{digest.hexdigest()}"
    return _DIGESTS[key]


def fingerprint(spec: dict[str, Any]) -> dict[str, Any]:
    """``spec`` with every existing checkpoint file under :data:`CHECKPOINT_KEYS` replaced by its digest."""
    def digest(value):
        if isinstance(value, str) and value and Path(value).is_file():
            return file_digest(value)
        return value

    out = dict(spec)
    for key in CHECKPOINT_KEYS:
        if isinstance(out.get(key), (list, tuple)):
            out[key] = [digest(v) for v in out[key]]
        elif key in out:
            out[key] = digest(out[key])
    return out


def _recorded_fingerprint(record: dict, spec: dict, schema: type | None) -> dict | None:
    found = record.get("fingerprint") or (fingerprint(record["spec"]) if isinstance(record.get("spec"), dict) else None)
    if found is None or schema is None:
        return found
    # a record written before a field existed matches when that field is at its default
    return {k: v for k, v in with_added_defaults(found, schema).items() if k in found or k in spec}


def differences(recorded: dict, requested: dict) -> list[str]:
    """``key: recorded X, requested Y`` for every key whose value differs."""
    return [f"{k}: recorded {recorded.get(k, '<missing>')!r}, requested {requested.get(k, '<missing>')!r}"
            for k in sorted(set(recorded) | set(requested)) if recorded.get(k, "<missing>") != requested.get(k, "<missing>")]


def read_record(folder: Path) -> dict | None:
    """The stage record of ``folder`` (``None`` if there is none or it is unreadable)."""
    marker = Path(folder) / MARKER
    try:
        return json.loads(marker.read_text()) if marker.is_file() else None
    except (json.JSONDecodeError, OSError):
        return None


def completed(folder: Path, spec: dict, schema: type | None = None) -> dict | None:
    """The recorded result if ``folder`` holds a completed stage with this spec, else ``None``.

    Specs are compared by :func:`fingerprint` (consumed checkpoints by content); with the stage's
    config ``schema``, a record written before a field existed matches when that field is at its
    default (:func:`~torchrl_suas.runs.config.with_added_defaults`).
    """
    record = read_record(folder)
    return record if record is not None and _matches(record, spec, schema) else None


def _matches(record: dict, spec: dict, schema: type | None) -> bool:
    found = _recorded_fingerprint(record, spec, schema)
    return found is not None and spec_hash(found) == spec_hash(fingerprint(spec))


class PipelineProgress:
    """One progress display for a whole pipeline: the running stage and an ETA over all stages.

    ``plan`` maps each stage name to its estimated cost (seconds on a 2-core CPU, from the rates in
    the README's performance table). The bar counts estimated seconds of work done; a skipped stage
    leaves the total, so tqdm's ETA is calibrated on the stages that actually ran. Each stage's own bar
    (training: reward, NMAC rate, losses; evaluation: episodes) sits below it with the live metrics.
    """

    def __init__(self, plan: dict[str, float], enabled: bool = True, desc: str = "pipeline"):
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


def up_to_date(name: str, folder: Path, spec: dict, log=print, schema: type | None = None,
               verify: Callable[[dict], str | None] | None = None) -> dict | None:
    """The record of ``folder`` if it holds this stage with the same spec (see :func:`completed` for
    ``schema``) and ``verify(record)`` finds its outputs consistent (it returns a reason if not);
    ``None`` (the stage has to run) otherwise. A record that does not match is reported with every
    differing key."""
    folder = Path(folder)
    requested = fingerprint(spec)
    old = read_record(folder)
    record = old if old is not None and _matches(old, spec, schema) else None
    reason = verify(record) if record is not None and verify is not None else None
    if reason is not None:
        log(f"[{name}] recorded outputs do not match the record ({reason}): running it again")
        record = None
    elif record is None and old is not None:
        found = _recorded_fingerprint(old, spec, schema) or {}
        log(f"[{name}] the recorded config differs; running it again:\n  "
            + "\n  ".join(differences(found, requested) or ["(an unreadable record)"]))
    if record is not None:
        log(f"[{name}] up to date (skipped; {record['wall_s']:.0f} s when it ran)")
    return record


def record_stage(name: str, folder: Path, spec: dict, result: dict, wall_s: float, log=print) -> dict:
    """Write ``<folder>/stage.json`` for a stage that has just completed; returns the record."""
    requested = fingerprint(spec)
    record = {"stage": name, "hash": spec_hash(requested), "spec": spec, "fingerprint": requested, "result": result,
              "wall_s": wall_s, "finished": time.strftime("%Y-%m-%d %H:%M:%S")}
    write_json_atomic(Path(folder) / MARKER, record)
    log(f"[{name}] done in {record['wall_s']:.0f} s")
    return record


def run_stage(name: str, folder: Path, spec: dict, fn: Callable[[], dict], log=print,
              progress: PipelineProgress | None = None, schema: type | None = None,
              verify: Callable[[dict], str | None] | None = None) -> dict:
    """Run ``fn`` unless the stage is :func:`up_to_date`; returns its record (:func:`record_stage`)."""
    record = up_to_date(name, folder, spec, log=log, schema=schema, verify=verify)
    if record is not None:
        if progress is not None:
            progress.skipped(name)
        return record
    log(f"[{name}] running")
    if progress is not None:
        progress.started(name)
    start = time.perf_counter()
    result = fn()
    record = record_stage(name, folder, spec, result, time.perf_counter() - start, log=log)
    if progress is not None:
        progress.finished(name)
    return record
