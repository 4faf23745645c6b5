"""Plumbing shared by the recipes: run folders, threads and seeds, torchrl loggers."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

import torch
from torchrl.record.loggers.csv import CSVLogger

from torchrl_suas.runs.config import LoggerConfig, RecipeConfig, save_resolved
from torchrl_suas.runs.run_folder import claim_run_dir, release_run_dir


def prepare_run(cfg: RecipeConfig, recipe: str, continues: bool = False) -> Path:
    """Claim the run folder (:mod:`~torchrl_suas.runs.run_folder`: created, or refused if it
    holds another run, unless the run ``continues`` it or ``cfg.overwrite``), write the resolved
    config, set torch threads and the global seed."""
    run_dir = claim_run_dir(cfg.run_dir, recipe, continues=continues, overwrite=cfg.overwrite)
    save_resolved(cfg, run_dir)
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    return run_dir


def finish_run(run_dir: Path, recipe: str) -> None:
    """Release the run folder and say where the run's outputs are."""
    release_run_dir(run_dir)
    print(f"{recipe}: run folder {run_dir}")


@contextmanager
def owned_run(cfg: RecipeConfig, recipe: str, continues: bool = False) -> Iterator[Path]:
    """:func:`prepare_run` ... :func:`finish_run` around a recipe's work."""
    run_dir = prepare_run(cfg, recipe, continues=continues)
    try:
        yield run_dir
    finally:
        finish_run(run_dir, recipe)


def make_logger(cfg: LoggerConfig, run_dir: Path, exp_name: str):
    """A torchrl logger writing under ``run_dir`` (``None`` for backend ``none``)."""
    if cfg.backend == "none":
        return None
    if cfg.backend == "csv":
        return CSVLogger(exp_name=exp_name, log_dir=str(run_dir / "logs"))
    from torchrl.record.loggers.wandb import WandbLogger  # imported only when used: it needs wandb, an option

    return WandbLogger(exp_name=exp_name, save_dir=str(run_dir), project=cfg.project,
                       offline=cfg.wandb_mode == "offline", mode=cfg.wandb_mode)
