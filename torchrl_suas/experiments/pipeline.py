"""The stages of a multi-run experiment (``ablate``, ``reproduce``): training runs and evaluation sweeps.

Every function runs one restartable stage (:func:`torchrl_suas.runs.stages.run_stage`) in its
own folder and returns the stage record: training (:func:`training_stage`), an evaluation sweep
(:func:`evaluation_stage`) and checkpoint selection on validation traffic (:func:`selection_stage`). Training stages resume from the folder's latest checkpoint
when a previous attempt was interrupted; evaluation stages continue an interrupted sweep (its finished
rollouts kept).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from torchrl_suas.analysis.tables import read_results_csv
from torchrl_suas.evaluation.config import EvalConfig
from torchrl_suas.evaluation.resume import PARTIAL_EPISODES
from torchrl_suas.evaluation.selection import candidate_label, write_selection
from torchrl_suas.evaluation.sweep import run_evaluation
from torchrl_suas.io.checkpoint import CheckpointError, load_checkpoint, run_checkpoints
from torchrl_suas.runs.config import ConfigError, one_line, parse_config, to_dict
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
#: Every policy a reproduction can train, in report order: the teacher, the robust policy, the variants.
POLICIES = ("nominal", "robust", *(name for name in VARIANTS if name != "full"))

#: Fields that do not change a stage's outputs (excluded from its hash); ``policy`` is an alias that
#: ``EvalConfig`` resolves into ``policies``, ``workers`` only spreads its policies over processes;
#: ``overwrite`` and ``fork`` only say what happens to an existing run folder; ``backend`` and ``ray``
#: only say where the rollouts run (the rows are the same).
_VOLATILE = ("run_dir", "resume", "progress", "threads", "logger", "device", "policy", "workers", "overwrite", "fork",
             "backend", "ray")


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


def training_overrides(folder: Path, settings: dict[str, Any], common: dict[str, Any]) -> list[str]:
    """The overrides of a training stage (recipe ``train`` or ``robust``) in ``folder``."""
    return _overrides({**settings, **common}) + [f"run_dir={folder}"]


def training_spec(recipe: str, cfg) -> dict:
    """What a training stage's outputs depend on (its record's spec)."""
    return {"recipe": recipe, **_spec(cfg)}


def train_in_folder(recipe: str, folder: Path, overrides: list[str], log=print, cfg=None) -> dict:
    """A training stage's work: train in ``folder``, or resume from its latest checkpoint; returns the
    stage result (``resumed_from_iteration``: the checkpoint's iteration it continued from, 0 if none)."""
    schema, run = PHASES[recipe]
    folder = Path(folder)
    cfg = cfg if cfg is not None else parse_config(schema, overrides)
    resumed = _latest_iteration(folder)
    summary = _resume_or_start(folder, schema, overrides, cfg, run, log)
    return {"checkpoint": str(folder / "checkpoints" / "final.pt"),
            "agent_transitions": summary["agent_transitions"], "iterations": summary["iteration"],
            "agent_transitions_per_s": summary["agent_transitions_per_s"],
            "resumed_from_iteration": resumed,
            "command": "torchrl-suas " + recipe + " " + " ".join(overrides)}


def training_record(record: dict, folder: Path) -> dict:
    """``record`` pointing at the checkpoint where the folder is now (it may have moved since)."""
    return {**record, "result": {**record["result"], "checkpoint": str(Path(folder) / "checkpoints" / "final.pt")}}


def training_stage(name: str, recipe: str, folder: Path, settings: dict[str, Any], common: dict[str, Any],
                   log=print, progress=None) -> dict:
    """Train (or resume, or skip) one policy with recipe ``train`` or ``robust`` in ``folder``."""
    schema, _ = PHASES[recipe]
    folder = Path(folder)
    overrides = training_overrides(folder, settings, common)
    cfg = parse_config(schema, overrides)

    def verify(record: dict) -> str | None:
        return _checkpoint_matches(folder / "checkpoints" / "final.pt", cfg)

    def go():
        return train_in_folder(recipe, folder, overrides, log, cfg)

    record = run_stage(name, folder, training_spec(recipe, cfg), go, log=log, progress=progress, schema=schema,
                       verify=verify)
    return training_record(record, folder)


def _latest_iteration(folder: Path) -> int:
    """The iteration of ``folder``'s latest checkpoint (0 if there is none or it is unreadable)."""
    latest = folder / "checkpoints" / "latest.pt"
    try:
        return int(load_checkpoint(latest)["state"]["counters"]["iteration"]) if latest.is_file() else 0
    except (CheckpointError, KeyError, TypeError, ValueError):
        return 0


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


def _continue_or_replace(folder: Path, overrides: list[str], cfg: EvalConfig, log) -> EvalConfig:
    """The config of an evaluation stage that has to run: an interrupted sweep of the same config in
    ``folder`` is resumed (its finished rollouts kept); other content is moved aside (``overwrite``)."""
    if not holds_run(folder):
        return cfg
    if (folder / PARTIAL_EPISODES).is_file():
        try:
            return parse_config(EvalConfig, overrides + [f"resume={folder}"])
        except ConfigError as err:
            log(f"cannot resume the sweep in {folder}; moving it aside and starting afresh: {one_line(err)}")
    return parse_config(EvalConfig, overrides + ["overwrite=true"])


def evaluation_stage(name: str, folder: Path, policies: dict[str, str], teacher: str, settings: dict[str, Any],
                     common: dict[str, Any], log=print, progress=None) -> dict:
    """Evaluate ``policies`` (label -> checkpoint or baseline name) over the R grid in ``folder``."""
    folder = Path(folder)
    overrides = _overrides({**settings, **common}) + [
        f"run_dir={folder}", f"policies=[{','.join(policies.values())}]", f"labels=[{','.join(policies)}]",
        f"teacher={teacher}"]
    cfg = parse_config(EvalConfig, overrides)

    def go():
        out = run_evaluation(_continue_or_replace(folder, overrides, cfg, log))
        return {"summary_csv": str(folder / "summary.csv"), "episodes_csv": str(folder / "episodes.csv"),
                "command": "torchrl-suas evaluate " + " ".join(overrides), "summary": out["summary"]}

    record = run_stage(name, folder, {"recipe": "evaluate", **_spec(cfg)}, go, log=log, progress=progress,
                       verify=lambda record: None if (folder / "episodes.csv").is_file() else "episodes.csv is missing")
    return {**record, "result": {**record["result"], "summary_csv": str(folder / "summary.csv"),
                                 "episodes_csv": str(folder / "episodes.csv")}}


def selection_stage(name: str, folder: Path, run_folder: Path, teacher: str, settings: dict[str, Any],
                    common: dict[str, Any], max_delay: float = 60.0, log=print, progress=None) -> dict:
    """Checkpoint selection on validation traffic (:mod:`torchrl_suas.evaluation.selection`) of the
    training run in ``run_folder``: the :func:`evaluation_stage` of its checkpoints in
    ``<folder>/validation`` (``settings`` and ``common`` as there; up to date when its checkpoints'
    contents and config are), then the rule, written to ``<folder>/selection.csv`` / ``.md``.

    A run folder without checkpoints is a CheckpointError. Returns the sweep's record with
    ``result["checkpoint"]`` the chosen checkpoint,
    ``result["selected_iteration"]`` its iteration and ``result["fallback"]`` whether no candidate met
    ``max_delay``."""
    folder = Path(folder)
    found = run_checkpoints(run_folder, required=True)
    policies = {candidate_label(iteration): str(path) for iteration, path in found}
    record = evaluation_stage(name, folder / "validation", policies, teacher, settings, common, log=log,
                              progress=progress)
    chosen, fallback = write_selection(folder, run_folder, common["eval_seed"], found,
                                          read_results_csv(folder / "validation" / "strongest.csv"), max_delay)
    log(f"[{name}] chose iteration {chosen['iteration']} of {run_folder} (validation score {chosen['score']:.3f}"
        f"{'; no candidate met the delay bound' if fallback else ''})")
    return {**record, "result": {**record["result"], "checkpoint": chosen["path"],
                                 "selected_iteration": chosen["iteration"], "fallback": fallback,
                                 "selection_csv": str(folder / "selection.csv")}}
