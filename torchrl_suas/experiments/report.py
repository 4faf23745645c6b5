"""Figures, results tables and ``report.md`` of a reproduction (paper Figs. 1, 3, 4, 5).

The statistics, tables and Figs. 1, 3 and 5 live in :mod:`torchrl_suas.analysis` (re-exported here,
so the experiments import the report's parts from one place); this module adds Fig. 4 (a rollout's
snapshot, :func:`torchrl_suas.evaluation.rollout.rollout`), the robustness section, and
:func:`write_report`. ``python -m torchrl_suas.experiments.report results.csv ...`` prints the NMAC
and minimum-separation tables across several runs.
"""

from __future__ import annotations

import argparse
import platform
from pathlib import Path

import tensordict
import torch
import torchrl
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import ExplorationType

from torchrl_suas.analysis.claims import PAPER_CLAIMS, claims_section
from torchrl_suas.analysis.figures import figure_1, figure_3, figure_5
from torchrl_suas.analysis.tables import (
    ci_table,
    combine_seeds,
    improvements,
    read_results_csv,
    results_table,
    wide_table,
    write_results_csv,
)
from torchrl_suas.envs import AirspaceEnv
from torchrl_suas.evaluation.rollout import rollout
from torchrl_suas.experiments.pipeline import POLICIES
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.pretrained import info, shipped_name, training_log
from torchrl_suas.transforms import airspace_spoof_transform

__all__ = ["PAPER_CLAIMS", "ci_table", "claims_section", "combine_seeds", "figure_1", "figure_3", "figure_4",
           "figure_5", "main", "read_results_csv", "results_table", "robustness_section", "selection_section", "shipped_section",
           "versions", "wide_table", "write_report", "write_results_csv"]


def figure_4(policy_ckpt: str, teacher_ckpt: str, scenario, path: Path, corruption_prob=0.35, steps=600,
             seed=4) -> Path:
    """A traffic snapshot under ``policy_ckpt`` at ``R = corruption_prob`` (first-order, teacher critic)."""
    from torchrl_suas.envs.render import render_airspace  # matplotlib: imported only to draw

    base = AirspaceEnv(scenario, batch_size=[1], seed=seed)
    policy = load_actor_critic(policy_ckpt, base).policy
    teacher = load_actor_critic(teacher_ckpt, base).critic
    env = TransformedEnv(base, airspace_spoof_transform(teacher, corruption_prob=corruption_prob, seed=seed))
    rollout(env, policy, seed, ExplorationType.DETERMINISTIC, steps=min(steps, scenario.horizon - 1))
    fig = render_airspace(base, 0, title=f"Fig. 4: robust policy at R = {corruption_prob} "
                                         f"(t = {int(base.time[0])} s, {int(base.active[0].sum())} aircraft)")
    fig.savefig(path, dpi=120)
    return path


def _ci_cell(s: dict) -> str:
    return f"{s['nmac_events_iqm']:.2f} [{s['nmac_events_iqm_lo']:.2f}, {s['nmac_events_iqm_hi']:.2f}]"


def _mean_cell(s: dict) -> str:
    return f"{s['nmac_events_mean']:.2f} [{s['nmac_events_ci_lo']:.2f}, {s['nmac_events_ci_hi']:.2f}]"


def _efficiency_cell(s: dict) -> str:
    return (f"{s['mean_delay_mean']:.0f} [{s['mean_delay_ci_lo']:.0f}, {s['mean_delay_ci_hi']:.0f}] s, "
            f"{s.get('completed_fraction', float('nan')):.2f}")


def _entropy_table(checkpoints: dict[int, dict[str, str]], order: list[str]) -> str:
    """Final training entropy (``loss/entropy``, mean of the last 5 iterations) of every evaluated
    checkpoint: ``checkpoints`` maps training seed -> policy -> checkpoint (shipped or a run's)."""
    lines = ["| policy | training seed | checkpoint | final entropy [nats] (ln 3 = 1.099) |", "|---|---|---|---|"]
    for seed, found in checkpoints.items():
        for policy in [p for p in order if p in found]:
            entropy = training_log(found[policy]).get("loss/entropy", float("nan"))
            shown = shipped_name(found[policy]) or found[policy]
            lines.append(f"| {policy} | {seed} | `{shown}` | {entropy:.3f} |")
    return "\n".join(lines)


def robustness_section(cells: list[dict], rows: list[dict], suite: list[str],
                       checkpoints: dict[int, dict[str, str]], reps: int = 2000) -> str:
    """The cross-seed robustness answer: NMAC IQM with 95% CIs under the paper's protocol and the
    strongest attack, greedy and sampled; efficiency next to it; P(improvement) of ``robust``
    against ``nominal`` and ``neither``; how often greedy and sampled disagree; the final training
    entropy of every evaluated checkpoint (``checkpoints``: training seed -> policy -> checkpoint)."""
    seeds = list(checkpoints)
    attacks = [suite[0]] + (["strongest"] if len(suite) > 1 else [])
    modes = list(dict.fromkeys(s["action_mode"] for s in cells))
    order = [p for p in POLICIES if any(s["policy"] == p for s in cells)]
    out = [f"## Robustness across training seeds {seeds} (95% nested bootstrap CIs)\n",
           f"Suite: {', '.join(f'`{a}`' for a in suite)}; `strongest` is, per (policy, training seed, R, action "
           "mode), the entry with the most NMAC events per episode (at R = 0 the first entry). CIs resample training "
           "seeds and episodes (`torchrl_suas.analysis.stats`); with one training seed they cover episode noise only "
           "and say nothing about training-run variance.\n"]
    for attack in attacks:
        for mode in modes:
            out += [f"### NMAC events per episode, IQM [95% CI]: {attack}, {mode}\n",
                    ci_table(cells, mode, attack, _ci_cell, order), "",
                    f"Mean NMAC events per episode [95% CI], {attack}, {mode}:\n",
                    ci_table(cells, mode, attack, _mean_cell, order), "",
                    f"Efficiency, {attack}, {mode}: mean delay per completed flight [95% CI], completed flights as a "
                    "fraction of the no-control baseline's on the same episodes\n",
                    ci_table(cells, mode, attack, _efficiency_cell, order), ""]
    pairs = []
    for reference in ("nominal", "neither"):
        pairs += [dict(p, reference=reference) for p in improvements(rows, reference=reference, reps=reps // 2)
                  if p["policy"] == "robust" and p["attack"] in attacks]
    if pairs:
        out += ["### P(robust has fewer NMAC events than the reference) [95% CI]\n",
                "| R | reference | attack | action mode | P(improvement) |", "|---|---|---|---|---|"]
        out += [f"| {p['R']:.2f} | {p['reference']} | {p['attack']} | {p['action_mode']} | "
                f"{p['p']:.2f} [{p['p_lo']:.2f}, {p['p_hi']:.2f}] |"
                for p in sorted(pairs, key=lambda p: (p["reference"], p["attack"], p["action_mode"], p["R"]))]
        out.append("")
    if len(modes) > 1:
        disagree = []
        for attack in attacks:
            g = {(s["policy"], s["R"]): s for s in cells if s["attack"] == attack and s["action_mode"] == modes[0]}
            for s in cells:
                if s["attack"] == attack and s["action_mode"] == modes[1] and (s["policy"], s["R"]) in g:
                    o = g[s["policy"], s["R"]]
                    if s["nmac_events_ci_lo"] > o["nmac_events_ci_hi"] or o["nmac_events_ci_lo"] > s["nmac_events_ci_hi"]:
                        disagree.append(f"{s['policy']} at R = {s['R']:.2f} ({attack}: {modes[0]} "
                                        f"{o['nmac_events_mean']:.2f}, {modes[1]} {s['nmac_events_mean']:.2f})")
        total = sum(1 for s in cells if s["action_mode"] == modes[1] and s["attack"] in attacks)
        out += ["### Greedy against sampled\n",
                f"Mean NMAC CIs that do not overlap: {len(disagree)} of {total} (policy, R, attack) cells"
                + (": " + "; ".join(disagree) if disagree else "") + ".\n"]
    out += ["### Final training entropy of the evaluated policies\n", _entropy_table(checkpoints, order), ""]
    return "\n".join(out) + "\n"


def versions() -> str:
    return (f"python {platform.python_version()}, torch {torch.__version__}, torchrl {torchrl.__version__}, "
            f"tensordict {tensordict.__version__}, {platform.machine()} with {torch.get_num_threads()} threads")


def shipped_section(names) -> str:
    """The shipped policies a ``pretrained=true`` run evaluated: how and how long each was trained."""
    rows = []
    for name in names:
        meta = info(name)
        wall = meta["counters"].get("wall_time", float("nan"))
        rows.append(f"| {name} | {wall:.0f} | {meta.get('training_wall_s_note', '')} | `{meta['command']}` |")
    return ("## Shipped policies (trained earlier, not by this run)\n\n"
            "| policy | training-loop wall-clock [s] | note | command |\n|---|---|---|---|\n" + "\n".join(rows) + "\n\n")


def selection_section(stages: list[dict]) -> str:
    """The chosen checkpoint of every checkpoint-selection stage among ``stages`` ("" if none)."""
    chosen = [s for s in stages if "selected_iteration" in s["result"]]
    rows = [f"| {s['stage']} | {s['result']['selected_iteration']} | `{s['result']['checkpoint']}` | "
            f"{'no: chosen among all' if s['result']['fallback'] else 'yes'} | `{s['result']['selection_csv']}` |"
            for s in chosen]
    return ("## Checkpoint selection on validation traffic\n\n"
            "The sweep evaluates each phase-2 policy's checkpoint chosen by the rule of "
            "`torchrl_suas.evaluation.selection` (the fewest NMACs under the strongest validation attack among "
            "the efficient candidates).\n\n"
            "| stage | chosen iteration | checkpoint | an efficient candidate existed | scores |\n|---|---|---|---|---|\n"
            + "\n".join(rows) + "\n\n") if chosen else ""


def write_report(run_dir: Path, summary: list[dict], stages: list[dict], config_yaml: str, command: str,
                 figures: dict[str, Path], shipped=(), robustness: str = "") -> Path:
    """``report.md``: figures, tables, config, commands, versions, wall-clock per stage, paper claims
    (and, for ``pretrained=true``, where the shipped policies come from)."""
    rel = {k: Path(v).relative_to(run_dir) for k, v in figures.items()}
    stage_rows = "\n".join(
        f"| {s['stage']} | {s['wall_s']:.0f} | `{s['result'].get('command', '')}` |" for s in stages)
    text = f"""# torchrl-suas reproduction report

Command: `{command}`

Versions: {versions()}

## Figures

""" + "\n".join(f"![{k}]({v})" for k, v in rel.items()) + f"""

## Results: the paper's protocol (mean ± std over the episodes of every training seed)

{results_table(summary)}

### NMAC events per episode

{wide_table(summary, "nmac_events")}

### Minimum separation [m]

{wide_table(summary, "min_separation", digits=0)}

## The paper's claims and ours

{claims_section(summary)}

{robustness}
{selection_section(stages)}## Stages (wall-clock seconds on this machine, when each stage ran)

| stage | wall-clock [s] | command |
|---|---|---|
{stage_rows}

""" + (shipped_section(shipped) if shipped else "") + f"""## Resolved config

```yaml
{config_yaml}```
"""
    path = run_dir / "report.md"
    path.write_text(text)
    return path


def main(argv=None) -> None:
    """``python -m torchrl_suas.experiments.report <results.csv> ...``: the NMAC and minimum-separation
    tables over several runs' results (one training seed each): mean ± std across them."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("results", nargs="+", type=Path)
    args = parser.parse_args(argv)
    summary = combine_seeds([read_results_csv(p) for p in args.results])
    order = [p for p in POLICIES if any(s["policy"] == p for s in summary)]
    print(f"NMAC events per episode (mean ± std across {len(args.results)} runs)\n")
    print(wide_table(summary, "nmac_events", order or None))
    print("\nMinimum separation [m]\n")
    print(wide_table(summary, "min_separation", order or None, digits=0))


if __name__ == "__main__":
    main()
