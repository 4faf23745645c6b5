"""The stages of a multi-run experiment (``ablate``, ``reproduce``): training runs and evaluation sweeps.

Every function runs one restartable stage (:func:`torchrl_suas.runs.stages.run_stage`) in its
own folder and returns the stage record. Training stages resume from the folder's latest checkpoint
when a previous attempt was interrupted.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from torchrl_suas.evaluation.config import EvalConfig
from torchrl_suas.evaluation.sweep import run_evaluation
from torchrl_suas.io.checkpoint import CheckpointError, load_checkpoint
from torchrl_suas.runs.config import one_line, parse_config, to_dict
from torchrl_suas.runs.run_folder import holds_run
from torchrl_suas.runs.stages import run_stage
from torchrl_suas.training.phases import PHASES

#: The ablation variants of the paper's Fig. 5: (lambda_inv, lambda_anchor) overrides of the robust
#: recipe ("full" is the robust policy itself).
VARIANTS: dict[str, dict[str, float]] = {
    "full": {},
    "inv_only": {"lambda_anchor": 0.0},
    "anchor_only": {"lambda_inv": 0.0},
    "neither": {"lambda_inv": 0.0, "lambda_anchor": 0.0},
}

#: Fields that do not change a stage's outputs (excluded from its hash); ``policy`` is an alias that
#: ``EvalConfig`` resolves into ``policies``, ``workers`` only spreads its policies over processes;
#: ``overwrite`` and ``fork`` only say what happens to an existing run folder.
_VOLATILE = ("run_dir", "resume", "progress", "threads", "logger", "device", "policy", "workers", "overwrite", "fork")


def _overrides(values: dict[str, Any], prefix: str = "") -> list[str]:
    out = []
    for key, value in values.items():
        if isinstance(value, dict):
            out += _overrides(value, f"{prefix}{key}.")
        elif isinstance(value, (list, tuple)):
            out.append(f"{prefix}{key}=[{','.join(str(v) for v in value)}]")
        else:
            out.append(f"{prefix}{key}={value}")
    return out


def _spec(cfg) -> dict:
    return {k: v for k, v in to_dict(cfg).items() if k not in _VOLATILE}


def training_stage(name: str, recipe: str, folder: Path, settings: dict[str, Any], common: dict[str, Any],
                   log=print, progress=None) -> dict:
    """Train (or resume, or skip) one policy with recipe ``train`` or ``robust`` in ``folder``."""
    schema, run = PHASES[recipe]
    folder = Path(folder)
    overrides = _overrides({**settings, **common}) + [f"run_dir={folder}"]
    cfg = parse_config(schema, overrides)
    spec = {"recipe": recipe, **_spec(cfg)}

    def go():
        summary = _resume_or_start(folder, schema, overrides, cfg, run, log)
        return {"checkpoint": str(folder / "checkpoints" / "final.pt"),
                "agent_transitions": summary["agent_transitions"], "iterations": summary["iteration"],
                "agent_transitions_per_s": summary["agent_transitions_per_s"],
                "command": "torchrl-suas " + recipe + " " + " ".join(overrides)}

    def verify(record: dict) -> str | None:
        return _checkpoint_matches(folder / "checkpoints" / "final.pt", cfg)

    record = run_stage(name, folder, spec, go, log=log, progress=progress, schema=schema, verify=verify)
    # the folder may have moved since the record was written: point at the checkpoint where it is now
    return {**record, "result": {**record["result"], "checkpoint": str(folder / "checkpoints" / "final.pt")}}


def _checkpoint_matches(path: Path, cfg) -> str | None:
    """Why a finished training stage's checkpoint does not match its config (``None`` if it does)."""
    if not path.is_file():
        return f"{path} is missing"
    try:
        state = load_checkpoint(path)["state"]
    except CheckpointError as err:
        return one_line(err)
    budget = state.get("config", {}).get("total_agent_transitions")
    done = state.get("counters", {}).get("agent_transitions", 0)
    if budget != cfg.total_agent_transitions or done < cfg.total_agent_transitions and not cfg.max_iterations:
        return (f"{path} was trained with total_agent_transitions={budget} ({done} done), the stage asks for "
                f"{cfg.total_agent_transitions}")
    return None


def _resume_or_start(folder: Path, schema, overrides, cfg, run, log):
    """Resume from ``folder``'s latest checkpoint; a checkpoint of another config is moved aside."""
    latest = folder / "checkpoints" / "latest.pt"
    if latest.is_file():
        try:
            return run(parse_config(schema, overrides + [f"resume={latest}"]))
        except CheckpointError as err:
            stale = folder.with_name(f"{folder.name}.stale-{int(time.time())}")
            log(f"cannot resume {latest}; moving it to {stale} and starting afresh: {err}")
            folder.rename(stale)
    if holds_run(folder):  # an attempt that stopped before its first checkpoint: moved aside, not mixed
        return run(parse_config(schema, overrides + ["overwrite=true"]))
    return run(cfg)


def evaluation_stage(name: str, folder: Path, policies: dict[str, str], teacher: str, settings: dict[str, Any],
                     common: dict[str, Any], log=print, progress=None) -> dict:
    """Evaluate ``policies`` (label -> checkpoint or baseline name) over the R grid in ``folder``."""
    folder = Path(folder)
    overrides = _overrides({**settings, **common}) + [
        f"run_dir={folder}", f"policies=[{','.join(policies.values())}]", f"labels=[{','.join(policies)}]",
        f"teacher={teacher}"]
    cfg = parse_config(EvalConfig, overrides)

    def go():
        # a stage that has to run again replaces the folder's unfinished or outdated content (moved aside)
        run_cfg = parse_config(EvalConfig, overrides + ["overwrite=true"]) if holds_run(folder) else cfg
        out = run_evaluation(run_cfg)
        return {"summary_csv": str(folder / "summary.csv"), "episodes_csv": str(folder / "episodes.csv"),
                "command": "torchrl-suas evaluate " + " ".join(overrides), "summary": out["summary"]}

    record = run_stage(name, folder, {"recipe": "evaluate", **_spec(cfg)}, go, log=log, progress=progress,
                       verify=lambda record: None if (folder / "episodes.csv").is_file() else "episodes.csv is missing")
    return {**record, "result": {**record["result"], "summary_csv": str(folder / "summary.csv"),
                                 "episodes_csv": str(folder / "episodes.csv")}}
