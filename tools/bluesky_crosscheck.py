"""The BlueSky cross-check of issue 17: our simulator against BlueSky on the same traffic.

    python tools/bluesky_crosscheck.py no-control [--episodes 50] [--waypoint-mode FLYBY] [--bank DEG] [--tag flyby]
    python tools/bluesky_crosscheck.py closed-loop [--episodes 30] [--probs 0 0.35 0.95] [--simulator both] [--tag all]
    python tools/bluesky_crosscheck.py closed-loop-bank [--bank 60] [--probs 0.95] [--tag r0.95]
    python tools/bluesky_crosscheck.py figure [--policy nominal] [--seed 20000]
    python tools/bluesky_crosscheck.py summary [--tag flyby]   # no_control_<tag>_summary.csv again from its CSVs
    python tools/bluesky_crosscheck.py render          # the tables of docs/bluesky-crosscheck.md from the CSVs

``no-control``: episodes ``seed0 .. seed0 + episodes - 1`` (one airspace each) in ``AirspaceEnv`` and
``BlueSkyAirspaceEnv`` with the hold action (:func:`torchrl_suas.experiments.crosscheck.no_control_crosscheck`);
writes ``no_control_<tag>_{flights,episodes,summary}.csv`` and ``trajectories_<tag>.png`` (episode seed0).

``closed-loop``: ``torchrl-suas evaluate`` of the policies with ``simulator=airspace max_batch=1`` and
``simulator=bluesky`` (the same seeds, so the same traffic) into ``closed-loop/<tag>/<simulator>/``, then
``closed_loop.csv`` over every tag: per (policy, R) each simulator's means with 95% CIs and the paired
difference. A run of one R (``--probs 0.35 --tag r0.35``) seeds its episodes ``seed0 + e`` as a run of all.

Every output goes to ``--out`` (default ``docs/results/bluesky-crosscheck``). BlueSky is the
``[bluesky]`` extra. The commands that made the shipped files are in ``docs/bluesky-crosscheck.md``.
"""

from __future__ import annotations

import argparse
import csv
import math
import re
import sys
import time
from pathlib import Path

import torch

from torchrl_suas.analysis.tables import rows_table

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "results" / "bluesky-crosscheck"
DOC = ROOT / "docs" / "bluesky-crosscheck.md"


def write_csv(path: Path, rows: list[dict]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, keys)
        writer.writeheader()
        writer.writerows(rows)


def read_csv(path: Path) -> list[dict]:
    with path.open() as f:
        return list(csv.DictReader(f))


def plot_traces(ours, theirs, network, path: Path, title: str) -> None:
    """The episode's tracks in both simulators (whole airspace, a zoom on a turn, and the position
    difference of every flight against its time in the air)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(17, 5.2), gridspec_kw={"width_ratios": [2.2, 1, 1.4]})
    wps = list(network.waypoint_positions().items())
    turn = next(xy for label, xy in wps if label == "WP3") if any(l == "WP3" for l, _ in wps) else wps[len(wps) // 2][1]
    for ax in axes[:2]:
        for route in network.routes:
            xs, ys = zip(*route.waypoints)
            ax.plot(xs, ys, color="0.85", lw=6, zorder=0)
        for fid in sorted(ours.tracks):
            a, b = ours.tracks[fid], theirs.tracks.get(fid, {})
            ax.plot(*zip(*[a[t] for t in sorted(a)]), color="tab:blue", lw=0.8)
            if b:
                ax.plot(*zip(*[b[t] for t in sorted(b)]), color="tab:red", lw=0.8, ls="--")
        ax.set_aspect("equal")
    axes[0].plot([], [], color="tab:blue", label="AirspaceEnv (ours)")
    axes[0].plot([], [], color="tab:red", ls="--", label="BlueSky 1.1.1")
    axes[0].legend(loc="lower right")
    axes[0].set(xlabel="x east (m)", ylabel="y north (m)", title=title)
    axes[1].plot(*turn, "k+", ms=12, mew=1.5, zorder=5)
    axes[1].set(xlim=(turn[0] - 150, turn[0] + 150), ylim=(turn[1] - 150, turn[1] + 150),
                title="zoom: the turn at WP3", xlabel="x east (m)")
    for fid in sorted(ours.tracks):
        a, b = ours.tracks[fid], theirs.tracks.get(fid, {})
        common = sorted(set(a) & set(b))
        if common:
            t0 = min(a)
            axes[2].plot([t - t0 for t in common], [math.dist(a[t], b[t]) for t in common], lw=0.7)
    axes[2].set(xlabel="time in the air (s)", ylabel="position difference (m)",
                title="per flight: |p_ours - p_bluesky|")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def no_control(args) -> None:
    from torchrl_suas.envs import ScenarioConfig
    from torchrl_suas.experiments.crosscheck import no_control_crosscheck, no_control_summary

    config = ScenarioConfig()
    seeds = list(range(args.seed0, args.seed0 + args.episodes))
    kwargs = {"waypoint_mode": args.waypoint_mode, "bank_deg": args.bank}
    start = time.perf_counter()
    flights, episodes, kept = no_control_crosscheck(config, seeds, kwargs, keep=lambda s: s == args.seed0)
    summary = no_control_summary(flights, episodes)
    tag = args.tag
    write_csv(args.out / f"no_control_{tag}_flights.csv", flights)
    write_csv(args.out / f"no_control_{tag}_episodes.csv", episodes)
    write_csv(args.out / f"no_control_{tag}_summary.csv", summary)
    ours, theirs = kept[args.seed0]
    setting = f"{args.waypoint_mode}, bank {args.bank or 25:g} deg"
    plot_traces(ours, theirs, config.network, args.out / f"trajectories_{tag}.png",
                f"no control, episode seed {args.seed0} ({setting})")
    print(rows_table(summary_rows(summary)))
    print(f"{len(seeds)} episodes in {time.perf_counter() - start:.0f} s; outputs in {args.out}")


def closed_loop(args) -> None:
    from torchrl_suas.evaluation.config import EvalConfig
    from torchrl_suas.evaluation.sweep import run_evaluation
    from torchrl_suas.experiments.crosscheck import closed_loop_table
    from torchrl_suas.runs.config import parse_config

    sims = ["airspace", "bluesky"] if args.simulator == "both" else [args.simulator]
    common = [f"policies=[{','.join(args.policies)}]", f"corruption_probs=[{','.join(map(str, args.probs))}]",
              f"episodes={args.episodes}", f"eval_seed={args.seed0}", f"workers={args.workers}",
              f"threads={args.threads}", "plot=false", "progress=false", f"attacks={args.attacks}", "overwrite=true"]
    for sim in sims:
        folder = args.out / "closed-loop" / args.tag / sim
        overrides = [*common, f"simulator={sim}", f"run_dir={folder}"] + (["max_batch=1"] if sim == "airspace" else [])
        print("torchrl-suas evaluate " + " ".join(overrides), flush=True)
        start = time.perf_counter()
        run_evaluation(parse_config(EvalConfig, overrides))
        print(f"{sim}: {time.perf_counter() - start:.0f} s", flush=True)
    # the table over every run folder (tag) that holds both simulators' episodes
    tags = [d for d in sorted((args.out / "closed-loop").iterdir())
            if all((d / sim / "episodes.csv").is_file() for sim in ("airspace", "bluesky"))]
    rows = {sim: [r for d in tags for r in read_csv(d / sim / "episodes.csv")] for sim in ("airspace", "bluesky")}
    if tags:
        table = closed_loop_table(rows["airspace"], rows["bluesky"])
        write_csv(args.out / "closed_loop.csv", table)
        print(f"closed-loop table over {[d.name for d in tags]}:")
        print(rows_table(closed_loop_rows(table)))


def _number(value: str):
    if value == "":
        return None
    try:
        return float(value)
    except ValueError:
        return value


def summary(args) -> None:
    """``no_control_<tag>_summary.csv`` again from the run's flight and episode CSVs."""
    from torchrl_suas.experiments.crosscheck import no_control_summary

    flights, episodes = ([{k: _number(v) for k, v in r.items()} for r in read_csv(args.out / f"no_control_{args.tag}_{x}.csv")]
                         for x in ("flights", "episodes"))
    rows = no_control_summary(flights, episodes)
    write_csv(args.out / f"no_control_{args.tag}_summary.csv", rows)
    print(rows_table(summary_rows(rows)))


def closed_loop_bank(args) -> None:
    """The BlueSky side of ``closed-loop`` with BlueSky's bank angle set (``BANK``): the rollouts
    of ``evaluate simulator=bluesky`` (same tasks, seeds, policies, attack transforms and
    exploration, :mod:`torchrl_suas.evaluation.sweep`) on ``BlueSkyAirspaceEnv(bank_deg=...)``,
    into ``closed-loop/<tag>/bluesky_bank<deg>/episodes.csv``; then ``closed_loop_bank<deg>.csv``
    against ``closed-loop/<tag>/airspace``."""
    from torchrl.envs import TransformedEnv
    from torchrl.envs.utils import ExplorationType

    from torchrl_suas.envs.bluesky_env import BlueSkyAirspaceEnv
    from torchrl_suas.evaluation.config import EvalConfig
    from torchrl_suas.evaluation.rollout import rollout
    from torchrl_suas.evaluation.sweep import attack_transform, load_policy, sweep_tasks
    from torchrl_suas.experiments.crosscheck import closed_loop_table
    from torchrl_suas.runs.config import parse_config

    cfg = parse_config(EvalConfig, [f"policies=[{','.join(args.policies)}]",
                                    f"corruption_probs=[{','.join(map(str, args.probs))}]",
                                    f"episodes={args.episodes}", f"eval_seed={args.seed0}", f"attacks={args.attacks}",
                                    "simulator=bluesky"])
    folder = args.out / "closed-loop" / args.tag / f"bluesky_bank{args.bank:g}"
    rows, start_time = [], time.perf_counter()
    for name, label, train_seed, mode, attack, start, chunk in sweep_tasks(cfg):
        seed = cfg.eval_seed + start
        base = BlueSkyAirspaceEnv(cfg.scenario(), seed=seed, bank_deg=args.bank)
        policy, model = load_policy(name, base, seed)
        probs = torch.tensor([r for r, _ in chunk])
        spec = next(sp for sp in cfg.suite() if sp.label == attack)
        transform = attack_transform(cfg, spec, model, base, probs, seed) if model is not None else None
        env = TransformedEnv(base, transform) if transform is not None else base
        exploration = ExplorationType.DETERMINISTIC if mode == "greedy" else ExplorationType.RANDOM
        metrics = rollout(env, policy, seed, exploration).metrics
        rows += [{"policy": label, "train_seed": train_seed, "R": r, "action_mode": mode, "attack": attack,
                  "episode": e, **{k: float(v[i]) for k, v in metrics.items()}} for i, (r, e) in enumerate(chunk)]
        print(f"{label} R={chunk[0][0]:g} episode {chunk[0][1]}: NMAC {rows[-1]['nmac_events']:g} "
              f"({time.perf_counter() - start_time:.0f} s)", flush=True)
    write_csv(folder / "episodes.csv", rows)
    ours = read_csv(args.out / "closed-loop" / args.tag / "airspace" / "episodes.csv")
    table = closed_loop_table(ours, rows)
    write_csv(args.out / f"closed_loop_bank{args.bank:g}.csv", table)
    print(rows_table(closed_loop_rows(table)))


def figure(args) -> None:
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from torchrl_suas.envs import AirspaceEnv, ScenarioConfig
    from torchrl_suas.envs.bluesky_env import BlueSkyAirspaceEnv
    from torchrl_suas.experiments.crosscheck import trace_episode
    from torchrl_suas.models.compact import ActiveAgentsPolicy
    from torchrl_suas.models.loading import load_actor_critic
    from torchrl_suas.pretrained import shipped_path

    config = ScenarioConfig()
    traces = []
    for env in (AirspaceEnv(config, batch_size=[1], seed=args.seed), BlueSkyAirspaceEnv(config, seed=args.seed)):
        policy = None
        if args.policy != "no_control":
            policy = ActiveAgentsPolicy(load_actor_critic(shipped_path(args.policy), env).policy)
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            traces.append(trace_episode(env, policy=policy))
    plot_traces(*traces, config.network, args.out / f"trajectories_{args.policy}.png",
                f"{args.policy} (greedy, R = 0), episode seed {args.seed}")
    for name, t in zip(("ours", "bluesky"), traces):
        m = t.metrics
        print(f"{name}: NMAC {m['nmac_events']:g}, min sep {m['min_separation']:.1f} m, "
              f"completed {m['completed_flights']:g}, delay {m['mean_delay']:.1f} s")


# ------------------------------------------------------------------------------------ tables
def _f(x, nd=1) -> str:
    x = float(x)
    return "nan" if x != x else f"{x:.{nd}f}"


def summary_rows(summary: list[dict]) -> list[dict]:
    out = []
    for r in summary:
        frac = "identical" in r["quantity"]
        value = f"{float(r['value']):.0%}" if frac else _f(r["value"], 2)
        met = {"True": "yes", "False": "**no**", True: "yes", False: "**no**"}.get(r["met"], "")
        out.append({"quantity": r["quantity"], "measured": value, "max": _f(r["max"], 2), "target": r["target"],
                    "met": met})
    return out


METRICS = {"nmac_events": (2, "NMAC/ep"), "min_separation": (1, "min sep (m)"), "mean_delay": (1, "delay (s)")}


def closed_loop_rows(table: list[dict], metrics=tuple(METRICS)) -> list[dict]:
    """Per (policy, R): each metric's mean [95% CI] in both simulators and the paired difference."""
    out = []
    for r in table:
        row = {"policy": r["policy"], "R": _f(r["R"], 2), "episodes": r["episodes"]}
        for m in metrics:
            nd, name = METRICS[m]
            for tag, label in (("ours", "ours"), ("bluesky", "BlueSky"), ("diff", "BlueSky - ours (paired)")):
                row[f"{name} {label}"] = (f"{_f(r[f'{m}_{tag}'], nd)} [{_f(r[f'{m}_{tag}_lo'], nd)}, "
                                          f"{_f(r[f'{m}_{tag}_hi'], nd)}]")
        out.append(row)
    return out


def render(args) -> None:
    """Replace every ``<!-- BEGIN <name> -->`` ... ``<!-- END <name> -->`` block of the doc with the
    table of ``<name>`` from the CSVs in ``--out``: ``no_control_<tag>``, or ``<csv name>:<metric>`` for
    ``closed_loop.csv`` / ``closed_loop_bank<deg>.csv``."""
    text = DOC.read_text()

    def table(match: re.Match) -> str:
        name = match.group(1)
        no_control = name.startswith("no_control_")
        path = args.out / (f"{name}_summary.csv" if no_control else f"{name.partition(':')[0]}.csv")
        if not path.is_file():
            print(f"{path} is missing: block {name} left as it is")
            return match.group(0)
        rows = read_csv(path)
        body = rows_table(summary_rows(rows) if no_control else closed_loop_rows(rows, [name.partition(":")[2]]))
        return f"<!-- BEGIN {name} -->\n{body}\n<!-- END {name} -->"

    DOC.write_text(re.sub(r"<!-- BEGIN (\S+) -->.*?<!-- END \1 -->", table, text, flags=re.S))
    print(f"updated {DOC}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--seed0", type=int, default=20_000, help="seed of the first episode (evaluate's eval_seed)")
    parser.add_argument("--threads", type=int, default=1)
    sub = parser.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("no-control")
    p.add_argument("--episodes", type=int, default=50)
    p.add_argument("--waypoint-mode", default="FLYBY", choices=["FLYBY", "FLYOVER"])
    p.add_argument("--bank", type=float, default=None, help="BlueSky bank angle (deg); default BlueSky's 25")
    p.add_argument("--tag", default="flyby")
    p = sub.add_parser("closed-loop")
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--probs", type=float, nargs="+", default=[0.0, 0.35, 0.95])
    p.add_argument("--policies", nargs="+", default=["no_control", "nominal", "robust"])
    p.add_argument("--attacks", default="paper", help="an evaluate attacks= value (paper, strongest, ...)")
    p.add_argument("--simulator", default="both", choices=["both", "airspace", "bluesky"])
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--tag", default="all", help="run folder closed-loop/<tag>/<simulator> (the table joins every tag)")
    p = sub.add_parser("closed-loop-bank")
    p.add_argument("--bank", type=float, default=60.0)
    p.add_argument("--episodes", type=int, default=30)
    p.add_argument("--probs", type=float, nargs="+", default=[0.95])
    p.add_argument("--policies", nargs="+", default=["nominal", "robust"])
    p.add_argument("--attacks", default="paper")
    p.add_argument("--tag", default="r0.95")
    p = sub.add_parser("figure")
    p.add_argument("--policy", default="nominal")
    p.add_argument("--seed", type=int, default=20_000)
    p = sub.add_parser("summary")
    p.add_argument("--tag", default="flyby")
    sub.add_parser("render")
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    {"no-control": no_control, "closed-loop": closed_loop, "closed-loop-bank": closed_loop_bank, "figure": figure,
     "summary": summary, "render": render}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
