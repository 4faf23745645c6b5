"""Evaluation recipe: safety of policies over a grid of corruption rates R (the paper's Fig. 3).

``torchrl-suas evaluate`` (the default config, the README's main job) sweeps the shipped ``nominal``
and ``robust`` policies over the paper's grid R = 0, 0.05, ..., 1 with 50 episodes per R, attacked by
the first-order adversary of the shipped nominal teacher's critic. The paper's protocol is the same
with ``episodes=100``; any other sweep is a few overrides away, e.g. ``torchrl-suas evaluate
policies=[no_control,path/to/checkpoint.pt] corruption_probs=[0,0.5,1] teacher=path/to/nominal.pt``.

Every (R, episode) pair of a sweep is one airspace of a batched rollout (``max_batch`` airspaces per
rollout), with R set per airspace in :class:`~torchrl_suas.transforms.GPSSpoofTransform`; so the paper's
21 x 100 grid is two large rollouts per policy, not 2,100 small ones. Episodes use fixed seeds
(``eval_seed``), and greedy actions unless ``greedy=false``.

Outputs in the run folder: ``episodes.csv`` / ``episodes.json`` (one row per policy, R and episode,
with every metric of :mod:`torchrl_suas.envs.metrics`), ``summary.csv`` / ``summary.md`` (mean, std
and standard error per policy and R), ``fig3_safety_vs_R.png`` and a printed table.
"""

from __future__ import annotations

import csv
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import torch
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, RandomPolicy
from torchrl_suas.envs.metrics import METRIC_NAMES
from torchrl_suas.models.compact import ActiveAgentsPolicy
from torchrl_suas.recipes.common import prepare_run
from torchrl_suas.recipes.config import RecipeConfig, check

BASELINES = ("no_control", "random")
ATTACK_TARGETS = ("teacher", "policy_critic", "policy_actor")
PAPER_GRID = [round(0.05 * i, 2) for i in range(21)]  # Sec. IV-B: R = 0, 0.05, ..., 1
SUMMARY_METRICS = ("nmac_events", "min_separation", "nmac_time", "los_events", "completed_flights", "mean_delay")


@dataclass
class EvalConfig(RecipeConfig):
    policies: list = field(default_factory=lambda: ["nominal", "robust"])  # shipped names, baselines or files
    policy: str = ""  # shorthand for policies=[<policy>], e.g. policy=robust
    labels: list = field(default_factory=list)  # display names (default: the policy strings)
    episodes: int = 50  # per R; the paper's protocol is 100
    corruption_probs: list = field(default_factory=lambda: list(PAPER_GRID))
    attack: str = "first_order"
    attack_target: str = "teacher"  # whose gradient: teacher (paper) | policy_critic | policy_actor
    teacher: str = "nominal"  # checkpoint (or shipped name) whose critic drives gradient attacks
    greedy: bool = True
    max_batch: int = 1050
    eval_seed: int = 20_000
    plot: bool = True
    workers: int = 0  # processes running the batched rollouts in parallel; 0: up to the CPU count

    def __post_init__(self):
        super().__post_init__()
        if self.policy:
            self.policies = [self.policy]
        check(len(self.policies) > 0, "policies", "a non-empty list", self.policies)
        check(self.episodes >= 1, "episodes", ">= 1", self.episodes)
        check(len(self.corruption_probs) > 0 and all(0.0 <= float(r) <= 1.0 for r in self.corruption_probs),
              "corruption_probs", "a non-empty list of values in [0, 1]", self.corruption_probs)
        check(self.attack_target in ATTACK_TARGETS, "attack_target", f"one of {ATTACK_TARGETS}", self.attack_target)
        check(self.max_batch >= 1, "max_batch", ">= 1", self.max_batch)
        check(self.workers >= 0, "workers", ">= 0 (0: automatic)", self.workers)
        check(not self.labels or len(self.labels) == len(self.policies), "labels",
              f"empty or one label per policy ({len(self.policies)})", self.labels)
        for p in self.policies:
            check(p in BASELINES or Path(str(p)).is_file() or _is_shipped(str(p)), "policies",
                  f"baseline names {BASELINES}, shipped policy names or existing checkpoint files", p)
        check(not self.teacher or Path(self.teacher).is_file() or _is_shipped(self.teacher), "teacher",
              "empty, a shipped policy name or an existing checkpoint file", self.teacher)
        gradient = self.attack in ("first_order", "pgd") and self.attack_target == "teacher"
        check(not (gradient and any(float(r) > 0 for r in self.corruption_probs)) or bool(self.teacher), "teacher",
              f"set (e.g. teacher=nominal) for attack={self.attack} at R > 0", self.teacher)


def _is_shipped(name: str) -> bool:
    try:
        from torchrl_suas.pretrained import shipped_path
    except ImportError:
        return False
    return shipped_path(name) is not None


def _checkpoint_path(name: str) -> Path:
    if Path(name).is_file():
        return Path(name)
    from torchrl_suas.pretrained import shipped_path

    return shipped_path(name)


def load_policy(name: str, env: AirspaceEnv, seed: int):
    """``(policy module, actor-critic or None)`` for a baseline name or a trained checkpoint."""
    if name == "no_control":
        return NoControlPolicy(), None
    if name == "random":
        return RandomPolicy(seed=seed, device=env.device), None
    from torchrl_suas.recipes.policies import load_actor_critic

    model = load_actor_critic(_checkpoint_path(name), env, device=env.device)
    return ActiveAgentsPolicy(model.policy), model


def _attack_transform(cfg: EvalConfig, model, env: AirspaceEnv, probs: torch.Tensor, seed: int):
    """The GPS corruption transform for one batched rollout (None when every R is 0)."""
    if not (probs > 0).any():
        return None
    from torchrl_suas.transforms import GPSSpoofTransform
    from torchrl_suas.transforms.attacks import make_attack

    critic, kwargs = None, {}
    if cfg.attack_target == "teacher" and cfg.attack in ("first_order", "pgd"):
        if not cfg.teacher:
            raise ValueError("teacher: gradient attacks need the nominal teacher checkpoint (teacher=<path>)")
        from torchrl_suas.recipes.policies import load_actor_critic

        critic = load_actor_critic(_checkpoint_path(cfg.teacher), env, device=env.device).critic
    elif cfg.attack_target == "policy_critic":
        if model is None:
            raise ValueError("attack_target=policy_critic: the policy has no critic (a baseline?)")
        critic = model.critic
    elif cfg.attack_target == "policy_actor" or cfg.attack == "policy_kl":
        if model is None:
            raise ValueError("attack_target=policy_actor: the policy has no actor network (a baseline?)")
        kwargs["policy"] = model.policy
    attack = make_attack(cfg.attack, **kwargs) if kwargs else cfg.attack
    # evaluation needs Xi only where an agent is corrupted (adv_for_all=False: ~R of the cost)
    return GPSSpoofTransform(critic, corruption_prob=probs, attack=attack, seed=seed, adv_for_all=False)


def _run_batch(cfg: EvalConfig, name: str, probs: torch.Tensor, seed: int, device) -> dict[str, torch.Tensor]:
    """One batched rollout of whole episodes; returns the final episode metrics ``[B]`` per name."""
    base = AirspaceEnv(cfg.scenario(), batch_size=[len(probs)], device=device, seed=seed)
    policy, model = load_policy(name, base, seed)
    transform = _attack_transform(cfg, model, base, probs.to(device), seed)
    env = TransformedEnv(base, transform) if transform is not None else base
    exploration = ExplorationType.DETERMINISTIC if cfg.greedy else ExplorationType.RANDOM
    with torch.no_grad(), set_exploration_type(exploration):
        td = env.reset()
        for _ in range(base.config.horizon):
            td = env.step(policy(td))
            metrics = td.get(("next", "episode"))
            td = step_mdp(td, exclude_action=False)
    return {k: metrics.get(k).cpu() for k in METRIC_NAMES}


def rollout_chunks(cfg: EvalConfig) -> list[tuple[int, list[tuple[float, int]]]]:
    """The sweep's ``(R, episode)`` pairs in batched rollouts of ``max_batch``: ``(start, pairs)``
    each, where ``start`` (the offset of the chunk) seeds that rollout."""
    pairs = [(float(r), e) for r in cfg.corruption_probs for e in range(cfg.episodes)]
    return [(start, pairs[start:start + cfg.max_batch]) for start in range(0, len(pairs), cfg.max_batch)]


def evaluate_chunk(cfg: EvalConfig, name: str, label: str, start: int, chunk: list, device) -> list[dict]:
    """Per-episode rows of one batched rollout of policy ``name`` (seed ``eval_seed + start``)."""
    probs = torch.tensor([r for r, _ in chunk])
    metrics = _run_batch(cfg, name, probs, seed=cfg.eval_seed + start, device=device)
    return [{"policy": label, "R": r, "episode": e, **{k: float(v[i]) for k, v in metrics.items()}}
            for i, (r, e) in enumerate(chunk)]


def evaluate_policy(cfg: EvalConfig, name: str, device, progress=None, label: str | None = None) -> list[dict]:
    """Per-episode rows for one policy over the whole R grid (batched ``max_batch`` at a time)."""
    rows = []
    for start, chunk in rollout_chunks(cfg):
        rows += evaluate_chunk(cfg, name, label or name, start, chunk, device)
        if progress is not None:
            progress.update(len(chunk))
    return rows


TABLE_METRICS = ("nmac_events", "min_separation", "nmac_time", "completed_flights", "mean_delay")


def group_by_policy_and_r(records: list[dict]) -> dict[tuple, list[dict]]:
    groups: dict[tuple, list[dict]] = {}
    for record in records:
        groups.setdefault((record["policy"], record["R"]), []).append(record)
    return groups


def add_statistics(entry: dict, name: str, values: list[float]) -> dict:
    """``<name>_mean``, ``<name>_std`` (population) and ``<name>_sem`` of ``values``, NaNs skipped."""
    x = torch.tensor(values, dtype=torch.float64)
    x = x[torch.isfinite(x)]
    n = x.numel()
    entry[f"{name}_mean"] = float(x.mean()) if n else math.nan
    entry[f"{name}_std"] = float(x.std(unbiased=False)) if n else math.nan
    entry[f"{name}_sem"] = float(x.std() / math.sqrt(n)) if n > 1 else math.nan
    return entry


def summarise(rows: list[dict]) -> list[dict]:
    """Mean, std and standard error per (policy, R) for :data:`SUMMARY_METRICS` (NaNs skipped)."""
    out = []
    for (policy, r), items in group_by_policy_and_r(rows).items():
        entry = {"policy": policy, "R": r, "episodes": len(items)}
        for k in SUMMARY_METRICS:
            add_statistics(entry, k, [it[k] for it in items])
        out.append(entry)
    return out


def markdown_table(summary: list[dict], metrics=TABLE_METRICS) -> str:
    """Markdown table, one row per summary entry (policy, R), each metric as mean ± std."""
    lines = ["| policy | R | " + " | ".join(metrics) + " |", "|---|---|" + "---|" * len(metrics)]
    for s in summary:
        cells = [f"{s[f'{m}_mean']:.2f} ± {s[f'{m}_std']:.2f}" for m in metrics]
        lines.append(f"| {s['policy']} | {s['R']:.2f} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        writer.writeheader()
        writer.writerows(rows)


def plot_safety_vs_r(summary: list[dict], path: Path, title: str = "Safety under GPS corruption") -> Path:
    """The paper's Fig. 3: NMAC events and minimum separation vs R, mean ± std bands per policy."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for policy in dict.fromkeys(s["policy"] for s in summary):
        pts = sorted((s for s in summary if s["policy"] == policy), key=lambda s: s["R"])
        r = [s["R"] for s in pts]
        for ax, metric, label in ((axes[0], "nmac_events", "NMAC events / episode"),
                                  (axes[1], "min_separation", "minimum separation [m]")):
            mean = torch.tensor([s[f"{metric}_mean"] for s in pts])
            std = torch.tensor([s[f"{metric}_std"] for s in pts])
            line, = ax.plot(r, mean, marker="o", ms=3, label=policy)
            ax.fill_between(r, mean - std, mean + std, color=line.get_color(), alpha=0.2)
            ax.set_xlabel("corruption probability R")
            ax.set_ylabel(label)
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _workers(cfg: EvalConfig, tasks: int) -> int:
    """How many evaluation processes: ``cfg.workers``, or one per rollout up to the CPU count."""
    if cfg.device != "cpu":
        return 1
    return max(1, min(cfg.workers or os.cpu_count() or 1, tasks))


def _evaluate_in_worker(cfg: EvalConfig, threads: int, *task) -> list[dict]:
    torch.set_num_threads(threads)
    return evaluate_chunk(cfg, *task, device=torch.device(cfg.device))


def _evaluate_all(cfg: EvalConfig, bar) -> list[dict]:
    """Rows of every policy, in policy order. Every batched rollout (policy, chunk of the grid) is
    independent and seeded by its chunk, so with several workers the rollouts are spread over
    processes with a share of the threads each; the rows are the same as the serial ones."""
    jobs = [(str(name), str(label)) for name, label in zip(cfg.policies, cfg.labels or cfg.policies)]
    tasks = [(name, label, start, chunk) for name, label in jobs for start, chunk in rollout_chunks(cfg)]
    workers = _workers(cfg, len(tasks))
    if workers == 1:
        rows = []
        for name, label in jobs:
            bar.set_postfix_str(label)
            rows += evaluate_policy(cfg, name, torch.device(cfg.device), progress=bar, label=label)
        return rows
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    threads = max(1, (cfg.threads or torch.get_num_threads()) // workers)
    bar.set_postfix_str(f"{len(tasks)} rollouts of {len(jobs)} policies in {workers} processes")
    with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(_evaluate_in_worker, cfg, threads, *task) for task in tasks]
        rows = []
        for future, task in zip(futures, tasks):
            rows += future.result()
            bar.update(len(task[-1]))
    return rows


def run(cfg: EvalConfig) -> dict:
    run_dir = prepare_run(cfg, "evaluate")
    total = len(cfg.policies) * len(cfg.corruption_probs) * cfg.episodes
    from tqdm.auto import tqdm

    with tqdm(total=total, desc="evaluate (episodes)", disable=not cfg.progress) as bar:
        rows = _evaluate_all(cfg, bar)
    summary = summarise(rows)
    _write_csv(run_dir / "episodes.csv", rows)
    (run_dir / "episodes.json").write_text(json.dumps(rows, indent=1))
    _write_csv(run_dir / "summary.csv", summary)
    table = markdown_table(summary)
    (run_dir / "summary.md").write_text(table + "\n")
    if cfg.plot:
        plot_safety_vs_r(summary, run_dir / "fig3_safety_vs_R.png")
    print(table)
    print(f"\nresults in {run_dir}")
    return {"run_dir": str(run_dir), "summary": summary}
