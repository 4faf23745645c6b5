"""Checkpoints of training runs and shipped policies (nominal and robust phases of Algorithm 1).

- :func:`save_checkpoint` writes atomically: a temporary file in the target directory, flushed and
  fsynced, then ``os.replace``; a failed write never leaves a partial file or harms the old one.
- :func:`load_checkpoint` uses ``torch.load(weights_only=True)`` and turns every failure (missing,
  truncated/corrupt, wrong format, newer version, mismatched metadata) into a
  :class:`CheckpointError` naming the path and the problem.
- :func:`load_state_dict_checked` compares keys and shapes before ``load_state_dict``, and lists
  every mismatch.
- :func:`get_rng_state` / :func:`set_rng_state` capture torch (CPU, CUDA, explicit
  ``torch.Generator``), python ``random`` and numpy global RNG states as tensors, ints, floats and
  strings only, so they stay ``weights_only``-loadable and a resumed CPU run is bit-identical.

File layout: ``{"format": "torchrl-suas-checkpoint", "version": 1, "metadata": {...}, "state": {...}}``.
"""

from __future__ import annotations

import os
import random
import re
import tempfile
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import torch

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_VERSION",
    "CheckpointError",
    "save_checkpoint",
    "load_checkpoint",
    "run_checkpoints",
    "resolve_checkpoint",
    "check_metadata",
    "load_state_dict_checked",
    "get_rng_state",
    "set_rng_state",
]

CHECKPOINT_FORMAT = "torchrl-suas-checkpoint"
CHECKPOINT_VERSION = 1

_SCALARS = (bool, int, float, str, type(None))


class CheckpointError(ValueError):
    """A checkpoint cannot be written, read, or does not match what the caller expects."""


def _check_serialisable(value: Any, where: str) -> None:
    """Reject anything ``torch.load(weights_only=True)`` could not read back."""
    if isinstance(value, (torch.Tensor, torch.Size, torch.dtype, torch.device) + _SCALARS):
        return
    if isinstance(value, Mapping):
        for k, v in value.items():
            if not isinstance(k, _SCALARS):
                raise CheckpointError(f"{where}: key {k!r} of type {type(k).__name__} is not weights_only-safe")
            _check_serialisable(v, f"{where}[{k!r}]")
        return
    if isinstance(value, (list, tuple)):
        for i, v in enumerate(value):
            _check_serialisable(v, f"{where}[{i}]")
        return
    raise CheckpointError(
        f"{where}: value of type {type(value).__name__} is not weights_only-safe "
        "(use tensors, dicts, lists, tuples, ints, floats, bools, strings or None)"
    )


def _fsync_directory(directory: Path) -> None:
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:  # e.g. not supported on this platform
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def save_checkpoint(path: str | os.PathLike, state: Mapping[str, Any], *, metadata: Mapping[str, Any] | None = None) -> Path:
    """Atomically write ``state`` (and ``metadata``) to ``path``; returns the path.

    ``state`` is e.g. ``{"model": module.state_dict(), "optimizer": optim.state_dict(),
    "rng": get_rng_state(), "step": 1000}``; ``metadata`` e.g. ``SUASActorCritic.metadata()``.
    Raises :class:`CheckpointError` (before touching the disk) if something is not
    ``weights_only``-loadable.
    """
    path = Path(path)
    if not isinstance(state, Mapping):
        raise CheckpointError(f"{path}: state must be a dict, got {type(state).__name__}")
    payload = {
        "format": CHECKPOINT_FORMAT,
        "version": CHECKPOINT_VERSION,
        "metadata": dict(metadata or {}),
        "state": dict(state),
    }
    _check_serialisable(payload, f"{path}: checkpoint")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            torch.save(payload, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp_name, path)
    except BaseException:
        try:
            os.unlink(tmp_name)
        except FileNotFoundError:
            pass
        raise
    _fsync_directory(path.parent)
    return path


def load_checkpoint(
    path: str | os.PathLike,
    *,
    map_location: str | torch.device | None = "cpu",
    expected_metadata: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """Read a checkpoint written by :func:`save_checkpoint`.

    Returns the dict ``{"format", "version", "metadata", "state"}``. With ``expected_metadata``
    (e.g. the current model's ``metadata()``), a differing entry is a :class:`CheckpointError`
    listing each difference (see :func:`check_metadata`).
    """
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # pickle/zip errors, EOF, unsafe globals, ...
        raise CheckpointError(
            f"{path}: cannot be read as a torch checkpoint (truncated, corrupt or not weights_only-safe): "
            f"{type(exc).__name__}: {exc}"
        ) from exc
    if not isinstance(payload, dict) or payload.get("format") != CHECKPOINT_FORMAT:
        raise CheckpointError(f"{path}: not a {CHECKPOINT_FORMAT} file (wrong format)")
    version = payload.get("version")
    if not isinstance(version, int) or not 1 <= version <= CHECKPOINT_VERSION:
        raise CheckpointError(f"{path}: unsupported checkpoint version {version!r} (this code reads 1..{CHECKPOINT_VERSION})")
    if not isinstance(payload.get("state"), dict) or not isinstance(payload.get("metadata"), dict):
        raise CheckpointError(f"{path}: malformed checkpoint (missing 'state' or 'metadata' dict)")
    if expected_metadata is not None:
        check_metadata(payload["metadata"], expected_metadata, path=path)
    return payload


def run_checkpoints(run_dir: str | os.PathLike, required: bool = False) -> list[tuple[int, Path]]:
    """``(iteration, path)`` of a run folder's periodic checkpoints (``checkpoints/iter_<n>.pt``) and
    its final one (``checkpoints/final.pt``, at the iteration its counters record), in training order.
    A final checkpoint written at a periodic one's iteration holds the same weights and replaces it.
    ``required``: a folder with neither is a :class:`CheckpointError` (else an empty list)."""
    found = sorted((int(m.group(1)), p) for p in Path(run_dir, "checkpoints").glob("iter_*.pt")
                   if (m := re.match(r"iter_(\d+)\.pt$", p.name)))
    final = Path(run_dir, "checkpoints", "final.pt")
    if final.is_file():
        iteration = int(load_checkpoint(final)["state"]["counters"]["iteration"])
        found = [(i, p) for i, p in found if i != iteration] + [(iteration, final)]
    if required and not found:
        raise CheckpointError(f"{run_dir} has no checkpoints/iter_*.pt nor checkpoints/final.pt")
    return found


def resolve_checkpoint(path: str | os.PathLike) -> Path | None:
    """``path`` if it is a file, ``<path>/checkpoints/latest.pt`` if it is a run folder holding one,
    else ``None``."""
    path = Path(path)
    if path.is_dir():
        path = path / "checkpoints" / "latest.pt"
    return path if path.is_file() else None


def _diff(found: Any, expected: Any, prefix: str) -> list[str]:
    if isinstance(found, Mapping) and isinstance(expected, Mapping):
        out: list[str] = []
        for key in sorted(set(found) | set(expected), key=str):
            name = f"{prefix}.{key}" if prefix else str(key)
            if key not in found:
                out.append(f"{name}: missing in checkpoint (expected {expected[key]!r})")
            elif key not in expected:
                out.append(f"{name}: unexpected in checkpoint ({found[key]!r})")
            else:
                out += _diff(found[key], expected[key], name)
        return out
    if isinstance(found, (list, tuple)) and isinstance(expected, (list, tuple)):
        found, expected = list(found), list(expected)
    return [] if found == expected else [f"{prefix}: checkpoint has {found!r}, expected {expected!r}"]


def check_metadata(found: Mapping[str, Any], expected: Mapping[str, Any], *, path: str | os.PathLike = "<checkpoint>") -> None:
    """Raise :class:`CheckpointError` listing every entry where ``found`` differs from ``expected``."""
    problems = _diff(found, expected, "")
    if problems:
        raise CheckpointError(f"{path}: metadata does not match the current model:\n  " + "\n  ".join(problems))


def load_state_dict_checked(
    module: torch.nn.Module,
    state_dict: Mapping[str, torch.Tensor],
    *,
    name: str = "model",
    path: str | os.PathLike = "<checkpoint>",
) -> None:
    """``module.load_state_dict(state_dict)``, after checking keys and shapes.

    Raises :class:`CheckpointError` listing missing keys, unexpected keys and shape mismatches
    instead of torch's traceback.
    """
    if not isinstance(state_dict, Mapping):
        raise CheckpointError(f"{path}: {name} state is a {type(state_dict).__name__}, not a state_dict")
    own = module.state_dict()
    missing = [k for k in own if k not in state_dict]
    unexpected = [k for k in state_dict if k not in own]
    shapes = [
        f"{k}: checkpoint {tuple(state_dict[k].shape)} vs model {tuple(own[k].shape)}"
        for k in own
        if k in state_dict and isinstance(state_dict[k], torch.Tensor) and state_dict[k].shape != own[k].shape
    ]
    problems = [f"missing keys: {missing}"] * bool(missing) + [f"unexpected keys: {unexpected}"] * bool(unexpected)
    problems += [f"shape mismatch {s}" for s in shapes]
    if problems:
        raise CheckpointError(f"{path}: {name} state_dict does not match the model:\n  " + "\n  ".join(problems))
    bad = next((k for k, v in state_dict.items() if isinstance(v, torch.Tensor) and v.is_floating_point()
                and not torch.isfinite(v).all()), None)
    if bad is not None:
        raise CheckpointError(f"{path}: {name} tensor {bad!r} holds non-finite values (NaN or inf)")
    module.load_state_dict(state_dict)


def _python_rng_state() -> dict[str, Any]:
    version, internal, gauss_next = random.getstate()
    return {"version": version, "internal": torch.tensor(internal, dtype=torch.int64), "gauss_next": gauss_next}


def _numpy_rng_state() -> dict[str, Any]:
    kind, keys, pos, has_gauss, cached = np.random.get_state(legacy=True)
    return {
        "kind": str(kind),
        "keys": torch.from_numpy(keys.astype(np.int64)),
        "pos": int(pos),
        "has_gauss": int(has_gauss),
        "cached_gaussian": float(cached),
    }


def get_rng_state(generators: Mapping[str, torch.Generator] | None = None) -> dict[str, Any]:
    """Capture torch CPU (and CUDA, if available), python ``random``, numpy and ``generators`` RNGs.

    Only tensors, ints, floats, strings and None: loadable with ``weights_only=True``.
    """
    state: dict[str, Any] = {
        "torch": torch.get_rng_state(),
        "python": _python_rng_state(),
        "numpy": _numpy_rng_state(),
        "generators": {name: g.get_state() for name, g in (generators or {}).items()},
    }
    if torch.cuda.is_available() and torch.cuda.is_initialized():
        state["cuda"] = torch.cuda.get_rng_state_all()
    return state


def set_rng_state(state: Mapping[str, Any], generators: Mapping[str, torch.Generator] | None = None) -> None:
    """Restore what :func:`get_rng_state` captured; ``generators`` must name the same generators."""
    wanted, saved = set(generators or {}), set(state.get("generators", {}))
    if wanted != saved:
        raise CheckpointError(f"RNG state has generators {sorted(saved)}, caller passed {sorted(wanted)}")
    torch.set_rng_state(state["torch"].cpu())
    py = state["python"]
    random.setstate((py["version"], tuple(int(x) for x in py["internal"].tolist()), py["gauss_next"]))
    nps = state["numpy"]
    keys = nps["keys"].numpy().astype(np.uint32)
    np.random.set_state((nps["kind"], keys, nps["pos"], nps["has_gauss"], nps["cached_gaussian"]))
    for name, g in (generators or {}).items():
        g.set_state(state["generators"][name].cpu())
    if "cuda" in state and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(state["cuda"])
