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

from torchrl_suas.recipes import report
from torchrl_suas.recipes.common import owned_run
from torchrl_suas.recipes.reproduce import ReproduceConfig, run_seed, stage_plan
from torchrl_suas.recipes.stages import PipelineProgress
from torchrl_suas.recipes.train import resolve_checkpoint

ABLATION_POLICIES = ("robust", "inv_only", "anchor_only", "neither")


@dataclass
class AblateConfig(ReproduceConfig):
    """``ReproduceConfig`` (preset budgets, sweep, ``train.*``) plus the teacher and optional full run."""

    teacher: str = ""
    full: str = ""

    def __post_init__(self):
        super().__post_init__()
        resolve_checkpoint(self.teacher, key="teacher")
        if self.full:
            resolve_checkpoint(self.full, key="full")


def run(cfg: AblateConfig) -> dict:
    if not cfg.run_dir:
        cfg.run_dir = str(Path("outputs") / f"ablate-{cfg.preset}")
    with owned_run(cfg, "ablate", continues=True) as root:
        return _ablate(cfg, root)


def _ablate(cfg: AblateConfig, root: Path) -> dict:
    full = str(resolve_checkpoint(cfg.full)) if cfg.full else ""
    seed = int(cfg.resolved("seeds")[0])
    given = {"nominal": str(resolve_checkpoint(cfg.teacher)), **({"robust": full} if full else {})}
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
