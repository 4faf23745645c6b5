"""``torchrl-suas reproduce preset=<name>``: the paper's experiments end to end, restartable.

Stages, per training seed, each in its own folder under the run folder and skipped when its
outputs exist and match its config hash (:mod:`torchrl_suas.runs.stages`):

1. ``seed<k>/nominal``: phase 1, the nominal teacher (``train`` recipe);
2. ``seed<k>/robust``: phase 2, Algorithm 1 (``robust`` recipe, teacher = stage 1);
3. ``seed<k>/<variant>``: the ablations ``inv_only``, ``anchor_only``, ``neither`` (``full`` is
   stage 2, not trained again);
4. ``seed<k>/select_<name>`` (with ``selection.enabled``, e.g. ``preset=tuned_warm_d005_sel``): each
   phase-2 run's checkpoints swept on validation traffic, and the one the rule of
   :mod:`torchrl_suas.evaluation.selection` chooses replaces its final checkpoint in the sweep;
5. ``seed<k>/eval``: the evaluation sweep of all five policies over the R grid, attacked by the
   first-order adversary of the nominal teacher's critic;
6. figures (Figs. 1, 3, 4, 5; with ``suite=strongest`` also the strongest attack across seeds),
   ``results.csv`` / ``results.md`` and ``report.md`` in the run folder.

Running the same command again after an interruption continues where it stopped: finished stages
are skipped and an interrupted training resumes from its latest checkpoint. The presets, the schema
and the stages are :mod:`torchrl_suas.experiments.reproduction`; the report is
:mod:`torchrl_suas.experiments.report`.
"""

from __future__ import annotations

import sys
from pathlib import Path

from torchrl_suas.analysis.figures import figure_strongest
from torchrl_suas.analysis.tables import pool_seeds, read_episodes_csv, write_csv
from torchrl_suas.evaluation.suite import SUITES
from torchrl_suas.experiments import report
from torchrl_suas.experiments.reproduction import PRESETS, ReproduceConfig, run_seeds, shipped_policies, stage_plan
from torchrl_suas.runs.config import scenario_of
from torchrl_suas.runs.config import to_yaml
from torchrl_suas.runs.ray_backend import backend_session
from torchrl_suas.runs.session import owned_run
from torchrl_suas.runs.stages import PipelineProgress

__all__ = ["ReproduceConfig", "run"]


def run(cfg: ReproduceConfig) -> dict:
    """The ``reproduce`` recipe; returns ``run_dir``, ``report``, the paper-protocol ``summary`` and the ``stages``."""
    if not cfg.run_dir:  # a fixed folder, so that the same command continues an interrupted run
        cfg.run_dir = str(Path("outputs") / f"reproduce-{cfg.preset}{'-pretrained' if cfg.pretrained else ''}")
    # backend=ray: Ray first (a bad ray.address leaves no folder), then every training stage a Ray task
    with backend_session(cfg), owned_run(cfg, "reproduce", continues=True) as root:
        return _reproduce(cfg, root)


def write_pooled(root: Path, per_seed: dict, suite: list[str]) -> tuple[list[dict], list[dict]]:
    """Pool the per-seed sweeps (:func:`~torchrl_suas.analysis.tables.pool_seeds`), write
    ``results_all.csv`` (every cell across seeds) and ``strongest.csv`` (per seed, the strongest attack)
    into ``root``, and return the cells and the pooled episode rows."""
    table, cells, pooled = pool_seeds(per_seed, suite)
    write_csv(root / "results_all.csv", cells)
    write_csv(root / "strongest.csv", table)
    return cells, pooled


def _reproduce(cfg: ReproduceConfig, root: Path) -> dict:
    seeds = [int(s) for s in cfg.resolved("seeds")]
    given = {seed: shipped_policies(cfg, seed) if cfg.pretrained else {} for seed in seeds}
    progress = PipelineProgress(stage_plan(cfg, seeds, given[seeds[0]]), enabled=cfg.progress, desc="reproduce")
    stages, per_seed, evaluated = [], {}, {}
    for seed, (records, checkpoints) in run_seeds(cfg, root, seeds, given, progress=progress).items():
        evaluated[seed] = checkpoints
        stages += records
        per_seed[seed] = (read_episodes_csv(records[-1]["result"]["episodes_csv"]), records[-1]["result"]["summary"])
    progress.close()
    suite = list(SUITES[cfg.suite])  # the entries SUITE_PROTOCOLS[cfg.suite] resolves to
    cells, pooled = write_pooled(root, per_seed, suite)
    summary = [s for s in cells if (s["action_mode"], s["attack"]) == ("greedy", suite[0])]  # the paper's protocol
    report.write_results_csv(summary, root / "results.csv")
    (root / "results.md").write_text(report.results_table(summary) + "\n")
    fig_dir = root / "figures"
    fig_dir.mkdir(exist_ok=True)
    nominal_ckpt, robust_ckpt = evaluated[seeds[0]]["nominal"], evaluated[seeds[0]]["robust"]
    scenario = scenario_of({**PRESETS[cfg.preset]["eval_env"], **cfg.env})
    figures = {
        "Fig. 1 airspace": report.figure_1(fig_dir / "fig1_airspace.png", scenario),
        "Fig. 3 nominal vs robust": report.figure_3(summary, fig_dir / "fig3_nominal_vs_robust.png"),
        "Fig. 4 snapshot": report.figure_4(robust_ckpt, nominal_ckpt, scenario, fig_dir / "fig4_snapshot_R035.png"),
        "Fig. 5 ablation": report.figure_5(summary, fig_dir / "fig5_ablation.png"),
    }
    if len(suite) > 1:
        figures["Strongest attack across training seeds"] = figure_strongest(cells, fig_dir / "fig_strongest.png")
    command = "torchrl-suas " + " ".join(["reproduce", *sys.argv[2:]]) if len(sys.argv) > 1 else "reproduce (API)"
    shipped = [Path(checkpoint).stem for found in given.values() for checkpoint in found.values()]
    robustness = report.robustness_section(cells, pooled, suite, evaluated)
    path = report.write_report(root, summary, stages, to_yaml(cfg), command, figures, shipped=shipped,
                               robustness=robustness)
    print(report.results_table(summary))
    print(f"\nreport: {path}")
    return {"run_dir": str(root), "report": str(path), "summary": summary, "stages": stages}
