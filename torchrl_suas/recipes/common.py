"""Plumbing shared by the recipes: run folders, threads and seeds, torchrl loggers."""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

import torch

from torchrl_suas.recipes.config import LoggerConfig, RecipeConfig, save_resolved


def prepare_run(cfg: RecipeConfig, recipe: str) -> Path:
    """Create the run folder, write the resolved config, set torch threads and the global seed."""
    run_dir = Path(cfg.run_dir) if cfg.run_dir else Path("outputs") / recipe / _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    run_dir.mkdir(parents=True, exist_ok=True)
    save_resolved(cfg, run_dir)
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    return run_dir


def make_logger(cfg: LoggerConfig, run_dir: Path, exp_name: str):
    """A torchrl logger writing under ``run_dir`` (``None`` for backend ``none``)."""
    if cfg.backend == "none":
        return None
    if cfg.backend == "csv":
        from torchrl.record.loggers.csv import CSVLogger

        return CSVLogger(exp_name=exp_name, log_dir=str(run_dir / "logs"))
    from torchrl.record.loggers.wandb import WandbLogger

    return WandbLogger(exp_name=exp_name, save_dir=str(run_dir), project=cfg.project,
                       offline=cfg.wandb_mode == "offline", mode=cfg.wandb_mode)
