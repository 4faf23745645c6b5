"""Checkpoints of a training run and how a run continues from one (in place, or as a fork).

A checkpoint (:func:`save_training_checkpoint`) holds the model, the optimiser, the value
normaliser, the global RNG states, the :class:`~torchrl_suas.training.loop.TrainState` counters, the
hooks' states and the resolved config. :func:`load_resume` reads one, checks that it was written by
the same recipe and that every config field outside :data:`RESUME_MUTABLE` matches, and decides where
the run continues: in place when it is its run folder's latest checkpoint, in a new folder
(``<run>-fork-it<k>``, with ``fork.json`` and the parent's logs up to the checkpoint) with
``fork=true`` or another ``run_dir``. An earlier checkpoint is never continued in place: that would
rewrite the later history.
"""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

from torchrl_suas.io.checkpoint import CheckpointError, get_rng_state, load_checkpoint, save_checkpoint
from torchrl_suas.models.loading import MODEL_STATE_KEY, checkpoint_metadata
from torchrl_suas.runs.config import checkpoint_path, config_differences, to_dict
from torchrl_suas.runs.run_folder import RunFolderError, check_run_dir
from torchrl_suas.training.config import TrainConfig

if TYPE_CHECKING:  # annotations only: the loop imports this module
    from torchrl_suas.training.loop import TrainContext, TrainHook

__all__ = ["RESUME_MUTABLE", "load_resume", "start_fork", "truncate_csv_logs", "hook_name",
           "save_training_checkpoint"]

#: Config fields that may differ between a checkpoint and the run resuming it (they do not change
#: what is computed). Everything else must match, or the resume is a CheckpointError.
RESUME_MUTABLE = ("run_dir", "resume", "progress", "logger", "threads", "device", "total_agent_transitions",
                  "max_iterations", "checkpoint_every", "overwrite", "fork")


def load_resume(cfg: TrainConfig, recipe: str) -> tuple[TrainConfig, dict, Path, Path | None]:
    """Read and check ``cfg.resume`` before any work: ``(cfg with run_dir set, payload, checkpoint path,
    parent run folder or None)``; the parent is set when the run continues as a fork."""
    ckpt_path = checkpoint_path(cfg.resume, "resume", shipped=False)
    payload = load_checkpoint(ckpt_path)
    if payload["metadata"].get("recipe") != recipe:
        raise CheckpointError(f"{ckpt_path}: written by recipe {payload['metadata'].get('recipe')!r}, "
                              f"cannot resume it with {recipe!r}")
    for key in (MODEL_STATE_KEY, "optimizer", "rng", "counters", "config"):
        if key not in payload["state"]:
            raise CheckpointError(f"{ckpt_path}: not a resumable training checkpoint (no {key!r})")
    _check_resume_config(payload["state"]["config"], cfg, ckpt_path)
    cfg, parent = _resume_target(cfg, ckpt_path, payload)
    return cfg, payload, ckpt_path, parent


def hook_name(hook: TrainHook, i: int) -> str:
    return hook.name or f"{type(hook).__name__}_{i}"


def _check_resume_config(found: dict, cfg: TrainConfig, path: Path) -> None:
    problems = config_differences(found, cfg, RESUME_MUTABLE)
    if problems:
        raise CheckpointError(f"{path}: cannot resume, the config differs from the checkpoint's:\n  "
                              + "\n  ".join(problems))


def _resume_target(cfg: TrainConfig, ckpt_path: Path, payload: dict) -> tuple[TrainConfig, Path | None]:
    """``(cfg with run_dir set, parent run folder or None)``: where a resumed run writes.

    In place (parent None) if ``ckpt_path`` is its run folder's latest checkpoint; a fork (a new folder)
    with ``fork=true`` or a different ``run_dir``; otherwise a RunFolderError naming ``resume``.
    """
    home = ckpt_path.parent.parent if ckpt_path.parent.name == "checkpoints" else None
    if home is None and not cfg.run_dir:
        raise RunFolderError(f"resume: {ckpt_path} is not in a run folder's checkpoints/: give the run a run_dir")
    in_place = home is not None and not cfg.fork and (not cfg.run_dir or Path(cfg.run_dir).resolve() == home.resolve())
    iteration = int(payload["state"]["counters"]["iteration"])
    if in_place:
        latest = home / "checkpoints" / "latest.pt"
        if latest.is_file() and latest.resolve() != ckpt_path.resolve():
            newest = int(load_checkpoint(latest)["state"]["counters"]["iteration"])
            if newest != iteration:
                raise RunFolderError(
                    f"resume: {ckpt_path} is iteration {iteration} of {home}, whose latest checkpoint is iteration "
                    f"{newest}; continuing here would rewrite iterations {iteration + 1}-{newest}: add fork=true "
                    f"(a new folder {home}-fork-it{iteration}) or give another run_dir")
        return dataclasses.replace(cfg, run_dir=str(home)), None
    run_dir = cfg.run_dir or str(_free_name(Path(f"{home}-fork-it{iteration}")))
    check_run_dir(run_dir)
    return dataclasses.replace(cfg, run_dir=run_dir), home or ckpt_path.parent


def _free_name(path: Path) -> Path:
    k = 0
    while (candidate := path if k == 0 else path.with_name(f"{path.name}-{k}")).exists():
        k += 1
    return candidate


def start_fork(run_dir: Path, parent: Path, ckpt_path: Path, payload: dict) -> None:
    """Record the fork's parent folder and checkpoint, and copy the parent's logs (if any) up to the checkpoint."""
    counters = payload["state"]["counters"]
    if parent is not None and (parent / "logs").is_dir() and not (run_dir / "logs").exists():
        shutil.copytree(parent / "logs", run_dir / "logs")
        truncate_csv_logs(run_dir, counters["agent_transitions"])
    (run_dir / "fork.json").write_text(json.dumps({"parent_run": str(parent), "parent_checkpoint": str(ckpt_path),
                                                   "iteration": counters["iteration"],
                                                   "agent_transitions": counters["agent_transitions"]}, indent=1))


def truncate_csv_logs(run_dir: Path, step: int) -> None:
    """Drop CSV log rows after ``step`` (logged after the checkpoint by a run that was killed)."""
    for csv in (run_dir / "logs").glob("*/scalars/**/*.csv"):
        lines = csv.read_text().splitlines()
        keep = [ln for ln in lines if ln and float(ln.split(",", 1)[0]) <= step]
        if len(keep) != len(lines):
            csv.write_text("".join(f"{ln}\n" for ln in keep))


def _checkpoint_state(ctx: TrainContext, hooks: Sequence[TrainHook]) -> dict:
    return {
        MODEL_STATE_KEY: ctx.ac.operator.state_dict(),
        "optimizer": ctx.optimizer.state_dict(),
        "rng": get_rng_state(),
        "counters": ctx.state.as_dict(),
        "config": to_dict(ctx.cfg),
        "value_norm": ctx.value_norm.state_dict() if ctx.value_norm is not None else {},
        "hooks": {hook_name(h, i): h.state_dict() for i, h in enumerate(hooks)},
    }


def save_training_checkpoint(ctx: TrainContext, hooks: Sequence[TrainHook], recipe: str, name: str) -> Path:
    """Write ``checkpoints/<name>.pt`` and ``checkpoints/latest.pt`` atomically; returns the first."""
    state = _checkpoint_state(ctx, hooks)
    meta = checkpoint_metadata(ctx.ac, recipe)
    folder = ctx.run_dir / "checkpoints"
    path = save_checkpoint(folder / f"{name}.pt", state, metadata=meta)
    save_checkpoint(folder / "latest.pt", state, metadata=meta)
    return path
