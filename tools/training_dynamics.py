"""Training dynamics of one or more training runs: per-iteration logs and checkpoint evaluations.

For every run folder (``train`` or ``robust`` recipe) it

1. reads the CSV logs (entropy, logit gap, clip fraction, per-term gradient norms, ...);
2. evaluates every periodic checkpoint and the final one on a fixed small evaluation set with the
   ``evaluate`` recipe, greedy and sampled actions (the same airspaces for every checkpoint and run:
   ``eval_seed``), at the given R values under the given attack;
3. writes ``dynamics.csv`` (one row per run and checkpoint), ``final.md`` (the last row of every run)
   and ``dynamics.png`` (six panels, 95% bootstrap CIs on the evaluation curves).

    python tools/training_dynamics.py --out docs/figures/dynamics-nominal \\
        --runs baseline=/work/runs/dyn/baseline ent0.01=/work/runs/dyn/ent0.01 --episodes 8

Each run's evaluation is the pipeline's evaluation stage
(``torchrl_suas.experiments.pipeline.evaluation_stage``) in ``<out>/eval-<label>``: a finished one of
the same checkpoints and config is reused, one of other checkpoints is evaluated again; ``--set
key=value`` passes further ``evaluate`` overrides. With ``--logged KEY ...``
nothing is evaluated: it prints, per run, the mean of the last 5 logged values of each key (e.g.
``loss/kl_inv grad/loss_inv/policy_head``) and writes them to ``<out>/logged.md``.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from pathlib import Path

from torchrl_suas.analysis.tables import read_episodes_csv, summarise, write_csv
from torchrl_suas.evaluation.selection import candidate_iteration, candidate_label
from torchrl_suas.experiments.pipeline import evaluation_stage
from torchrl_suas.io.checkpoint import run_checkpoints
from torchrl_suas.runs.config import ConfigError

#: Logged scalars reported per checkpoint (the value logged at the checkpoint's agent-transition count).
LOGGED = {
    "entropy": "loss/entropy",
    "logit_gap": "policy/logit_gap_median_intruders",
    "clip_fraction": "loss/clip_fraction",
    "grad_norm": "loss/grad_norm",
    "g_objective_encoder": "grad/loss_objective/encoder",
    "g_entropy_encoder": "grad/loss_entropy/encoder",
    "g_critic_encoder": "grad/loss_critic/encoder",
    "g_objective_policy_head": "grad/loss_objective/policy_head",
    "g_entropy_policy_head": "grad/loss_entropy/policy_head",
    "g_inv_encoder": "grad/loss_inv/encoder",
    "g_anchor_encoder": "grad/loss_anchor/encoder",
    "greedy_hold": "policy/greedy_share/hold",
    "sampled_hold": "policy/sampled_share/hold",
    "train_nmac_per_1k": "train/nmac_per_1k_agent_steps",
    "kl_inv": "loss/kl_inv",
}


def read_scalars(run_dir: Path) -> dict[str, list[tuple[float, float]]]:
    """Every CSV log of a run folder: ``{"loss/entropy": [(agent_transitions, value), ...], ...}``."""
    out = {}
    for path in sorted(Path(run_dir).glob("logs/*/scalars/**/*.csv")):
        key = str(path.relative_to(next(p for p in path.parents if p.name == "scalars")))[:-4]
        with path.open() as f:
            out[key] = [(float(a), float(b)) for a, b in csv.reader(f)]
    return out


def _at(series: list[tuple[float, float]], step: float, window: int = 5) -> float:
    """Mean of the last ``window`` values logged at or before ``step`` (NaN if none)."""
    values = [v for s, v in series if s <= step][-window:]
    return sum(values) / len(values) if values else math.nan


def evaluate_checkpoints(label: str, run_dir: Path, out: Path, args) -> list[dict]:
    """Summary rows (one per checkpoint, mode and R) of the run's checkpoints on the evaluation set."""
    folder = out / f"eval-{label}"
    policies = {candidate_label(iteration): str(path) for iteration, path in run_checkpoints(run_dir)}
    sweep = {"corruption_probs": list(args.corruption_probs), "action_modes": ["greedy", "sampled"],
             "episodes": args.episodes, "attacks": [args.attack], "plot": False, "bootstrap_reps": 1000}
    common = {"workers": args.workers, "threads": args.threads, "progress": False,
              **dict(item.partition("=")[::2] for item in args.set)}
    evaluation_stage(f"dynamics/{label}", folder, policies, args.teacher, sweep, common,
                     log=lambda msg: print(msg, file=sys.stderr))
    summary = summarise(read_episodes_csv(folder / "episodes.csv"), ci=True, reps=1000)
    for entry in summary:
        entry["iteration"] = candidate_iteration(entry["policy"])
    return summary


def dynamics_rows(label: str, run_dir: Path, evaluations: list[dict]) -> list[dict]:
    scalars = read_scalars(run_dir)
    steps = dict(scalars.get("train/iteration", []))
    by_iteration = {int(v): s for s, v in steps.items()}
    rows = []
    for entry in evaluations:
        step = by_iteration.get(entry["iteration"], math.nan)
        row = {"run": label, "iteration": entry["iteration"], "agent_transitions": step, "R": entry["R"],
               "action_mode": entry["action_mode"], "episodes": entry["episodes"]}
        for m in ("nmac_events", "mean_delay", "completed_flights"):
            row[m] = entry[f"{m}_mean"]
            row[f"{m}_lo"], row[f"{m}_hi"] = entry[f"{m}_ci_lo"], entry[f"{m}_ci_hi"]
        for name, key in LOGGED.items():
            row[name] = _at(scalars[key], step) if key in scalars else math.nan
        rows.append(row)
    return rows


def _fmt(x: float, digits: int = 2) -> str:
    return "n/a" if x != x else f"{x:.{digits}f}"


def final_table(rows: list[dict]) -> str:
    """Markdown: the last checkpoint of every run, greedy and sampled side by side (first R only)."""
    lines = ["| run | entropy | logit gap | clip frac. | ‖∇ent‖/‖∇obj‖ (policy head) | NMAC greedy | NMAC sampled "
             "| delay greedy (s) | delay sampled (s) | completed greedy | completed sampled |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    runs = list(dict.fromkeys(r["run"] for r in rows))
    r0 = rows[0]["R"]
    for run in runs:
        last = max(r["iteration"] for r in rows if r["run"] == run)
        cell = {r["action_mode"]: r for r in rows if r["run"] == run and r["iteration"] == last and r["R"] == r0}
        g, s = cell["greedy"], cell["sampled"]
        ratio = g["g_entropy_policy_head"] / g["g_objective_policy_head"] if g["g_objective_policy_head"] else math.nan

        def ci(r, m, d=2):
            return f"{_fmt(r[m], d)} [{_fmt(r[m + '_lo'], d)}, {_fmt(r[m + '_hi'], d)}]"

        lines.append(f"| {run} | {_fmt(g['entropy'], 3)} | {_fmt(g['logit_gap'], 3)} | {_fmt(g['clip_fraction'], 3)} "
                     f"| {_fmt(ratio)} | {ci(g, 'nmac_events')} | {ci(s, 'nmac_events')} | {ci(g, 'mean_delay', 0)} "
                     f"| {ci(s, 'mean_delay', 0)} | {_fmt(g['completed_flights'], 1)} | {_fmt(s['completed_flights'], 1)} |")
    return "\n".join(lines) + f"\n\n(last checkpoint of each run, R = {r0}, {rows[0]['episodes']} episodes per cell, " \
                              "mean [95% bootstrap CI]; logged columns: mean of the last 5 iterations)\n"


def plot(rows: list[dict], path: Path, r: float) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    runs = list(dict.fromkeys(x["run"] for x in rows))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for i, run in enumerate(runs):
        c = colors[i % len(colors)]
        greedy = sorted((x for x in rows if x["run"] == run and x["action_mode"] == "greedy" and x["R"] == r),
                        key=lambda x: x["iteration"])
        it = [x["iteration"] for x in greedy]
        axes[0, 0].plot(it, [x["entropy"] for x in greedy], color=c, label=run)
        axes[0, 1].plot(it, [x["logit_gap"] for x in greedy], color=c)
        ratio = [x["g_entropy_policy_head"] / x["g_objective_policy_head"] if x["g_objective_policy_head"] else math.nan
                 for x in greedy]
        axes[0, 2].plot(it, ratio, color=c)
        axes[1, 2].plot(it, [x["clip_fraction"] for x in greedy], color=c)
        for mode, style in (("greedy", "-"), ("sampled", "--")):
            pts = sorted((x for x in rows if x["run"] == run and x["action_mode"] == mode and x["R"] == r),
                         key=lambda x: x["iteration"])
            its = [x["iteration"] for x in pts]
            for ax, m in ((axes[1, 0], "nmac_events"), (axes[1, 1], "mean_delay")):
                ax.plot(its, [x[m] for x in pts], style, color=c)
                ax.fill_between(its, [x[m + "_lo"] for x in pts], [x[m + "_hi"] for x in pts], color=c, alpha=0.12)
    axes[0, 0].axhline(math.log(3), color="grey", lw=0.8, ls=":")
    titles = ["policy entropy (nats; dotted: ln 3)", "median top-2 logit gap (aircraft with intruders)",
              "‖∇ entropy term‖ / ‖∇ surrogate‖, policy head", f"NMAC / episode, R = {r} (solid greedy, dashed sampled)",
              "mean delay per completed flight (s)", "clip fraction"]
    for ax, title in zip(axes.flat, titles):
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("PPO iteration")
        ax.grid(alpha=0.3)
    axes[0, 2].set_yscale("log")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def logged_table(runs: list[tuple[str, Path]], keys: list[str]) -> str:
    """Markdown: per run, the mean of the last 5 logged values of every key (``n/a`` if not logged)."""
    lines = ["| run | iterations | " + " | ".join(keys) + " |", "|---|---|" + "---|" * len(keys)]
    for label, folder in runs:
        scalars = read_scalars(folder)
        last = scalars["train/iteration"][-1]
        lines.append(f"| {label} | {int(last[1])} | "
                     + " | ".join(_fmt(_at(scalars[k], last[0]), 4) if k in scalars else "n/a" for k in keys) + " |")
    return "\n".join(lines) + "\n\n(mean of the last 5 logged iterations)\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", nargs="+", required=True, help="label=run_folder ...")
    parser.add_argument("--out", required=True, type=Path)
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--corruption-probs", nargs="+", type=float, default=[0.0])
    parser.add_argument("--attack", default="first_order@teacher")
    parser.add_argument("--teacher", default="nominal")
    parser.add_argument("--workers", type=int, default=1)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--logged", nargs="+", default=[], help="only tabulate these logged keys (no evaluation)")
    parser.add_argument("--set", nargs="*", default=[], help="further evaluate overrides key=value")
    args = parser.parse_args(argv)
    runs = []
    for item in args.runs:
        label, _, folder = item.partition("=")
        if not folder or not Path(folder, "checkpoints").is_dir():
            print(f"--runs: {item!r} is not label=<run folder with checkpoints/>", file=sys.stderr)
            return 2
        runs.append((label, Path(folder)))
    args.out.mkdir(parents=True, exist_ok=True)
    if args.logged:
        table = logged_table(runs, args.logged)
        (args.out / "logged.md").write_text(table)
        print(table)
        return 0
    rows = []
    for label, folder in runs:
        try:
            rows += dynamics_rows(label, folder, evaluate_checkpoints(label, folder, args.out, args))
        except ConfigError as err:
            print(f"{label}: {err}", file=sys.stderr)
            return 2
    write_csv(args.out / "dynamics.csv", rows)
    (args.out / "final.md").write_text(final_table(rows))
    plot(rows, args.out / "dynamics.png", args.corruption_probs[0])
    print(final_table(rows))
    print(f"results in {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
