"""Figures, results tables and ``report.md`` of a reproduction (paper Figs. 1, 3, 4, 5)."""

from __future__ import annotations

import csv
import platform
from pathlib import Path

import torch

from torchrl_suas.analysis.figures import plot_safety_vs_r
from torchrl_suas.analysis.tables import (
    SUMMARY_METRICS,
    TABLE_METRICS,
    add_statistics,
    group_by_policy_and_r,
    markdown_table,
)

PAPER_CLAIMS = (
    "near-zero NMACs for the robust policy up to R ~ 0.35 (nominal: up to R ~ 0.25)",
    "at R = 0.95: about 18 NMACs per episode for the nominal policy against about 5 for the robust one",
    "comparable safety of both policies at R = 0",
)


def combine_seeds(per_seed: list[list[dict]]) -> list[dict]:
    """One summary over seeds: with one seed, the per-episode mean ± std; with several, mean ± std
    across the seeds' means (``seeds`` records how many)."""
    if len(per_seed) == 1:
        return [dict(s, seeds=1) for s in per_seed[0]]
    out = []
    for (policy, r), items in group_by_policy_and_r([s for summary in per_seed for s in summary]).items():
        entry = {"policy": policy, "R": r, "episodes": sum(i["episodes"] for i in items), "seeds": len(items)}
        for k in SUMMARY_METRICS:
            add_statistics(entry, k, [i[f"{k}_mean"] for i in items])
        out.append(entry)
    return out


def results_table(summary: list[dict], metrics=TABLE_METRICS) -> str:
    """:func:`markdown_table` sorted by policy, then R."""
    return markdown_table(sorted(summary, key=lambda s: (s["policy"], s["R"])), metrics)


def wide_table(summary: list[dict], metric: str, policies=None, digits: int = 2) -> str:
    """Markdown table of one metric (mean ± std), one row per R and one column per policy."""
    policies = list(policies or dict.fromkeys(s["policy"] for s in summary))
    cells = {(s["policy"], round(s["R"], 6)): s for s in summary}
    grid = sorted({r for _, r in cells})
    lines = ["| R | " + " | ".join(policies) + " |", "|---|" + "---|" * len(policies)]
    for r in grid:
        row = [f"{cells[p, r][f'{metric}_mean']:.{digits}f} ± {cells[p, r][f'{metric}_std']:.{digits}f}"
               if (p, r) in cells else "" for p in policies]
        lines.append(f"| {r:.2f} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def write_results_csv(summary: list[dict], path: Path) -> None:
    keys = ["policy", "R", "episodes", "seeds"] + [f"{m}_{s}" for m in SUMMARY_METRICS for s in ("mean", "std", "sem")]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(sorted(summary, key=lambda s: (s["policy"], s["R"])))


def figure_1(path: Path, scenario) -> Path:
    from torchrl_suas.envs.render import route_map

    fig = route_map(scenario)
    fig.savefig(path, dpi=120)
    return path


def figure_3(summary: list[dict], path: Path) -> Path:
    subset = [s for s in summary if s["policy"] in ("nominal", "robust")]
    return plot_safety_vs_r(subset, path, title="Fig. 3: nominal vs robust under first-order GPS corruption")


def figure_5(summary: list[dict], path: Path) -> Path:
    names = {"robust": "full", "inv_only": "inv_only", "anchor_only": "anchor_only", "neither": "neither"}
    subset = [dict(s, policy=names[s["policy"]]) for s in summary if s["policy"] in names]
    return plot_safety_vs_r(subset, path, title="Fig. 5: ablation of the invariance and anchor terms")


def figure_4(policy_ckpt: str, teacher_ckpt: str, scenario, path: Path, corruption_prob=0.35, steps=600,
             seed=4) -> Path:
    """A traffic snapshot under ``policy_ckpt`` at ``R = corruption_prob`` (first-order, teacher critic)."""
    from torchrl.envs import TransformedEnv
    from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

    from torchrl_suas.envs import AirspaceEnv
    from torchrl_suas.envs.render import render_airspace
    from torchrl_suas.models.loading import load_actor_critic
    from torchrl_suas.transforms import GPSSpoofTransform

    base = AirspaceEnv(scenario, batch_size=[1], seed=seed)
    policy = load_actor_critic(policy_ckpt, base).policy
    teacher = load_actor_critic(teacher_ckpt, base).critic
    env = TransformedEnv(base, GPSSpoofTransform(teacher, corruption_prob=corruption_prob, seed=seed))
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        for _ in range(min(steps, scenario.horizon - 1)):
            td = step_mdp(env.step(policy(td)), exclude_action=False)
    fig = render_airspace(base, 0, title=f"Fig. 4: robust policy at R = {corruption_prob} "
                                         f"(t = {int(base.time[0])} s, {int(base.active[0].sum())} aircraft)")
    fig.savefig(path, dpi=120)
    return path


def _closest(summary, policy, r):
    rows = [s for s in summary if s["policy"] == policy]
    return min(rows, key=lambda s: abs(s["R"] - r)) if rows else None


def _pairs(summary, lo: float, hi: float = 1.0):
    """(nominal, robust) summary rows at every R in [lo, hi] where both were evaluated."""
    nominal = {round(s["R"], 6): s for s in summary if s["policy"] == "nominal"}
    robust = {round(s["R"], 6): s for s in summary if s["policy"] == "robust"}
    return [(nominal[r], robust[r]) for r in sorted(set(nominal) & set(robust)) if lo - 1e-9 <= r <= hi + 1e-9]


def _verdict(ok: bool) -> str:
    return "**agree**" if ok else "**differ**"


def _direction(nominal: dict, robust: dict) -> str:
    better = robust["nmac_events_mean"] < nominal["nmac_events_mean"]
    return f"; robust {'safer' if better else 'less safe'} by {abs(nominal['nmac_events_mean'] - robust['nmac_events_mean']):.2f}"


def claims_section(summary: list[dict]) -> str:
    """Our numbers next to the paper's published claims, each with a plain agree / differ verdict."""
    lines = ["| claim (paper) | ours | verdict |", "|---|---|---|"]
    robust_low = [s for s in summary if s["policy"] == "robust" and s["R"] <= 0.35 + 1e-9]
    nominal_low = [s for s in summary if s["policy"] == "nominal" and s["R"] <= 0.25 + 1e-9]
    if robust_low:
        worst = max(robust_low, key=lambda s: s["nmac_events_mean"])
        nom = max(nominal_low, key=lambda s: s["nmac_events_mean"]) if nominal_low else None
        ours = (f"robust: at most {worst['nmac_events_mean']:.2f} NMAC/episode for R <= 0.35 (worst at R = "
                f"{worst['R']:.2f})" + (f"; nominal: at most {nom['nmac_events_mean']:.2f} for R <= 0.25" if nom else ""))
        lines.append(f"| {PAPER_CLAIMS[0]} | {ours} | {_verdict(worst['nmac_events_mean'] <= 0.2)} (<= 0.2) |")
    nom95, rob95 = _closest(summary, "nominal", 0.95), _closest(summary, "robust", 0.95)
    if nom95 and rob95:
        ok = rob95["nmac_events_mean"] < nom95["nmac_events_mean"]
        lines.append(f"| {PAPER_CLAIMS[1]} | at R = {nom95['R']:.2f}: nominal {nom95['nmac_events_mean']:.2f}, "
                     f"robust {rob95['nmac_events_mean']:.2f} NMAC/episode | {_verdict(ok)} on the ordering |")
    nom0, rob0 = _closest(summary, "nominal", 0.0), _closest(summary, "robust", 0.0)
    if nom0 and rob0:
        gap = abs(nom0["nmac_events_mean"] - rob0["nmac_events_mean"])
        sem = max(nom0.get("nmac_events_sem", 0.0) or 0.0, rob0.get("nmac_events_sem", 0.0) or 0.0)
        lines.append(f"| {PAPER_CLAIMS[2]} | at R = 0: nominal {nom0['nmac_events_mean']:.2f} ± "
                     f"{nom0['nmac_events_std']:.2f}, robust {rob0['nmac_events_mean']:.2f} ± "
                     f"{rob0['nmac_events_std']:.2f} NMAC/episode | {_verdict(gap <= sem)} (within one s.e. "
                     f"= {sem:.3f}{_direction(nom0, rob0) if gap > sem else ''}) |")
    high = _pairs(summary, 0.5)
    if high:
        fewer = [n["R"] for n, r in high if not r["nmac_events_mean"] < n["nmac_events_mean"]]
        wider = [n["R"] for n, r in high if not r["min_separation_mean"] > n["min_separation_mean"]]
        lines.append(f"| robust has strictly fewer NMACs than nominal at every R >= 0.5 (Fig. 3) | not at R = "
                     f"{', '.join(f'{x:.2f}' for x in fewer) or '-'} | {_verdict(not fewer)} |")
        lines.append(f"| robust keeps a larger mean minimum separation at every R >= 0.5 (Fig. 3) | not at R = "
                     f"{', '.join(f'{x:.2f}' for x in wider) or '-'} | {_verdict(not wider)} |")
    return "\n".join(lines)


def _ci_cell(s: dict) -> str:
    return f"{s['nmac_events_iqm']:.2f} [{s['nmac_events_iqm_lo']:.2f}, {s['nmac_events_iqm_hi']:.2f}]"


def _mean_cell(s: dict) -> str:
    return f"{s['nmac_events_mean']:.2f} [{s['nmac_events_ci_lo']:.2f}, {s['nmac_events_ci_hi']:.2f}]"


def ci_table(cells: list[dict], mode: str, attack: str, fmt, policies=None) -> str:
    """Markdown table, one row per R and one column per policy, of ``fmt(cell)`` for one
    (action mode, attack)."""
    chosen = [s for s in cells if s["action_mode"] == mode and s["attack"] == attack]
    policies = [p for p in (policies or dict.fromkeys(s["policy"] for s in chosen)) if any(s["policy"] == p for s in chosen)]
    by = {(s["policy"], round(s["R"], 6)): s for s in chosen}
    lines = ["| R | " + " | ".join(policies) + " |", "|---|" + "---|" * len(policies)]
    for r in sorted({r for _, r in by}):
        lines.append(f"| {r:.2f} | " + " | ".join(fmt(by[p, r]) if (p, r) in by else "" for p in policies) + " |")
    return "\n".join(lines)


def _efficiency_cell(s: dict) -> str:
    return (f"{s['mean_delay_mean']:.0f} [{s['mean_delay_ci_lo']:.0f}, {s['mean_delay_ci_hi']:.0f}] s, "
            f"{s.get('completed_fraction', float('nan')):.2f}")


def _entropy_table(names) -> str:
    from torchrl_suas.pretrained import info, shipped_path

    lines = ["| policy | final entropy [nats] (ln 3 = 1.099) |", "|---|---|"]
    for name in names:
        if shipped_path(name) is not None:
            entropy = info(name).get("training_log_summary", {}).get("loss/entropy", float("nan"))
            lines.append(f"| {name} | {entropy:.3f} |")
    return "\n".join(lines)


def robustness_section(cells: list[dict], rows: list[dict], suite: list[str], seeds: list[int],
                       reps: int = 2000) -> str:
    """The cross-seed robustness answer: NMAC IQM with 95% CIs under the paper's protocol and the
    strongest attack, greedy and sampled; efficiency next to it; P(improvement) of ``robust``
    against ``nominal`` and ``neither``; how often greedy and sampled disagree; final entropies."""
    from torchrl_suas.analysis.tables import improvements

    attacks = [suite[0]] + (["strongest"] if len(suite) > 1 else [])
    modes = list(dict.fromkeys(s["action_mode"] for s in cells))
    order = [p for p in ("nominal", "robust", "inv_only", "anchor_only", "neither") if any(s["policy"] == p for s in cells)]
    out = [f"## Robustness across training seeds {seeds} (95% stratified bootstrap CIs)\n",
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
    names = [p if seed == 0 else f"{p}_seed{seed}" for seed in seeds for p in order]
    out += ["### Final training entropy of the shipped policies\n", _entropy_table(names), ""]
    return "\n".join(out) + "\n"


def versions() -> str:
    import tensordict
    import torchrl

    return (f"python {platform.python_version()}, torch {torch.__version__}, torchrl {torchrl.__version__}, "
            f"tensordict {tensordict.__version__}, {platform.machine()} with {torch.get_num_threads()} threads")


def shipped_section(names) -> str:
    """The shipped policies a ``pretrained=true`` run evaluated: how and how long each was trained."""
    from torchrl_suas.pretrained import info

    rows = []
    for name in names:
        meta = info(name)
        wall = meta["counters"].get("wall_time", float("nan"))
        rows.append(f"| {name} | {wall:.0f} | {meta.get('training_wall_s_note', '')} | `{meta['command']}` |")
    return ("## Shipped policies (trained earlier, not by this run)\n\n"
            "| policy | training-loop wall-clock [s] | note | command |\n|---|---|---|---|\n" + "\n".join(rows) + "\n\n")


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
## Stages (wall-clock seconds on this machine, when each stage ran)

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


def read_results_csv(path: Path) -> list[dict]:
    """A ``results.csv`` / ``summary.csv`` back as summary rows (numbers as floats)."""
    with open(path, newline="") as f:
        return [{k: v if k == "policy" else float(v) for k, v in row.items()} for row in csv.DictReader(f)]


def main(argv=None) -> None:
    """``python -m torchrl_suas.recipes.report <results.csv> ...``: the NMAC and minimum-separation
    tables over several runs' results (one training seed each): mean ± std across them."""
    import argparse

    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("results", nargs="+", type=Path)
    args = parser.parse_args(argv)
    summary = combine_seeds([read_results_csv(p) for p in args.results])
    order = [p for p in ("nominal", "robust", "inv_only", "anchor_only", "neither") if any(s["policy"] == p for s in summary)]
    print(f"NMAC events per episode (mean ± std across {len(args.results)} runs)\n")
    print(wide_table(summary, "nmac_events", order or None))
    print("\nMinimum separation [m]\n")
    print(wide_table(summary, "min_separation", order or None, digits=0))


if __name__ == "__main__":
    main()
