"""``evaluate resume=<run folder>``: an interrupted or killed sweep continues where it stopped.

Every finished batched rollout's rows are in the run folder's :data:`PARTIAL_EPISODES`, appended as
each rollout ends (:func:`~torchrl_suas.evaluation.sweep.run_sweep`; Ctrl-C keeps the file). A
rollout's rows depend only on the config and its place in the grid, so a resumed sweep runs only the
rollouts whose rows are not all there, and writes the outputs of an uninterrupted sweep, byte for byte
(``tests/test_evaluate.py``).

The command is the interrupted one plus ``resume=<its run folder>``. Its config must equal the
folder's ``config.yaml`` but for :data:`RESUME_MUTABLE` (how the work is spread and shown, not what it
computes); anything else is a :class:`~torchrl_suas.runs.config.ConfigError` naming the keys, before
any work. A finished sweep (``summary.csv``) is not resumed.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from omegaconf import OmegaConf

from torchrl_suas.analysis.stats import episode_key
from torchrl_suas.runs.config import ConfigError, config_differences

__all__ = ["PARTIAL_EPISODES", "RESUME_MUTABLE", "check_resume", "finished_rollouts", "in_task_order",
           "read_partial", "task_keys"]

#: Every finished rollout's rows, one JSON object per line (survives a kill); removed once ``summary.csv`` is written.
PARTIAL_EPISODES = "episodes.partial.jsonl"
#: Keys a resumed sweep may change: the process layout, the progress bar, the figure.
RESUME_MUTABLE = ("run_dir", "resume", "overwrite", "progress", "threads", "workers", "backend", "ray", "plot")


def task_keys(cfg, task: tuple) -> list[tuple]:
    """The :func:`~torchrl_suas.analysis.stats.episode_key` of every row of one sweep task
    (:func:`~torchrl_suas.evaluation.sweep.sweep_tasks`), in the order
    :func:`~torchrl_suas.evaluation.sweep.evaluate_chunk` returns them."""
    name, label, train_seed, mode, attack, _, chunk = task
    return [episode_key({"policy": label, "train_seed": train_seed, "R": r, "action_mode": m, "attack": a, "episode": e})
            for m, a in cfg.task_cells(name, mode, attack) for r, e in chunk]


def read_partial(path: Path) -> list[dict]:
    """The rows of a :data:`PARTIAL_EPISODES` file. A last line without its newline (a write cut by a
    kill) is dropped; any other line that is not a JSON object is a ConfigError naming the file."""
    if not path.is_file():
        return []
    complete = path.read_text().split("\n")[:-1]  # the last piece: "" after a final newline, or a torn write
    rows = []
    for number, line in enumerate(complete, start=1):
        try:
            row = json.loads(line)
            episode_key(row)
        except (ValueError, TypeError, KeyError):
            raise ConfigError(f"resume: {path} line {number} is not an episode row") from None
        rows.append(row)
    return rows


def in_task_order(cfg, tasks: list[tuple], rows: list[dict]) -> tuple[dict[int, list[dict]], list[dict]]:
    """``(rows of every task whose rows are all in rows, by task index; those rows in task order)``.
    Two different rows with one key are a ValueError."""
    index: dict[tuple, dict] = {}
    for row in rows:
        key = episode_key(row)
        if index.setdefault(key, row) != row:
            raise ValueError(f"two different episode rows for {key}")
    done = {}
    for i, task in enumerate(tasks):
        keys = task_keys(cfg, task)
        if all(k in index for k in keys):
            done[i] = [index[k] for k in keys]
    return done, [row for i in sorted(done) for row in done[i]]


def finished_rollouts(cfg, tasks: list[tuple], run_dir: Path) -> dict[int, list[dict]]:
    """The rows of every task that finished before the sweep stopped (by task index). The partial
    file is rewritten (atomically) with those rows only: a rollout cut while its rows were written
    runs again."""
    path = Path(run_dir) / PARTIAL_EPISODES
    done, rows = in_task_order(cfg, tasks, read_partial(path))
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w") as f:
        f.writelines(json.dumps(r) + "\n" for r in rows)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)
    return done


def check_resume(cfg) -> str:
    """Check ``cfg.resume`` before any work; returns the run folder the sweep continues in."""
    folder = Path(cfg.resume)
    recorded = folder / "config.yaml"
    if not recorded.is_file():
        raise ConfigError(f"resume: {folder} is not the folder of an evaluate run (no config.yaml)")
    if (folder / "summary.csv").is_file():
        raise ConfigError(f"resume: {folder} holds a finished sweep (summary.csv); nothing to continue")
    if cfg.run_dir and Path(cfg.run_dir).resolve() != folder.resolve():
        raise ConfigError(f"run_dir: a resumed sweep continues in its own folder {folder}, got {cfg.run_dir!r} "
                          "(leave run_dir empty)")
    try:
        found = OmegaConf.to_container(OmegaConf.load(recorded), resolve=True)
    except Exception as err:  # noqa: BLE001  (any unreadable YAML)
        raise ConfigError(f"resume: {recorded} is not readable YAML ({type(err).__name__})") from None
    if not isinstance(found, dict):
        raise ConfigError(f"resume: {recorded} is not a config")
    problems = config_differences(found, cfg, RESUME_MUTABLE)
    if problems:
        raise ConfigError(f"resume: this sweep differs from {recorded}: " + "; ".join(problems))
    read_partial(folder / PARTIAL_EPISODES)  # a corrupt file is refused here, not after the folder is claimed
    return str(folder)
