"""``torchrl-suas ablate teacher=<nominal checkpoint>``: the ablation of the paper's Fig. 5.

Trains the variants of the robust recipe with the same budget and seed (``inv_only``:
lambda_anchor = 0; ``anchor_only``: lambda_inv = 0; ``neither``: adversarial PPO alone; plus
``full`` unless an existing robust checkpoint is given as ``full=``), evaluates all of them with the
evaluation recipe on the same grid (first-order attack from the teacher's critic) and draws Fig. 5.
Stages are restartable as in ``reproduce``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from torchrl_suas.experiments import report
from torchrl_suas.experiments.reproduction import ReproduceConfig, run_seed, stage_plan
from torchrl_suas.runs.config import checkpoint_path
from torchrl_suas.runs.ray_backend import backend_session
from torchrl_suas.runs.session import owned_run
from torchrl_suas.runs.stages import PipelineProgress

__all__ = ["AblateConfig", "run"]

ABLATION_POLICIES = ("robust", "inv_only", "anchor_only", "neither")


@dataclass
class AblateConfig(ReproduceConfig):
    """``ReproduceConfig`` (preset budgets, sweep, ``train.*``) plus the teacher and optional full run."""

    teacher: str = ""
    full: str = ""

    def __post_init__(self):
        super().__post_init__()
        checkpoint_path(self.teacher, "teacher", shipped=False)
        if self.full:
            checkpoint_path(self.full, "full", shipped=False)


def run(cfg: AblateConfig) -> dict:
    """The ``ablate`` recipe; returns ``run_dir``, the ``summary`` and the ``stages``."""
    if not cfg.run_dir:
        cfg.run_dir = str(Path("outputs") / f"ablate-{cfg.preset}")
    with backend_session(cfg), owned_run(cfg, "ablate", continues=True) as root:
        return _ablate(cfg, root)


def _ablate(cfg: AblateConfig, root: Path) -> dict:
    full = str(checkpoint_path(cfg.full, "full", shipped=False)) if cfg.full else ""
    seed = int(cfg.resolved("seeds")[0])
    given = {"nominal": str(checkpoint_path(cfg.teacher, "teacher", shipped=False)), **({"robust": full} if full else {})}
    progress = PipelineProgress(stage_plan(cfg, [seed], given, policies=ABLATION_POLICIES),
                                enabled=cfg.progress, desc="ablate")
    records, _ = run_seed(cfg, root, seed, given, policies=ABLATION_POLICIES, progress=progress)
    progress.close()
    summary = report.combine_seeds([records[-1]["result"]["summary"]])
    report.write_results_csv(summary, root / "results.csv")
    (root / "results.md").write_text(report.results_table(summary) + "\n")
    fig = report.figure_5(summary, root / "fig5_ablation.png")
    print(report.results_table(summary))
    print(f"\nFig. 5: {fig}")
    return {"run_dir": str(root), "summary": summary, "stages": records}
