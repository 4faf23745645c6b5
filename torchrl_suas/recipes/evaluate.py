"""Evaluation recipe: safety and efficiency of policies over a grid of corruption rates R (Fig. 3).

``torchrl-suas evaluate`` (the default config, the README's main job) sweeps the shipped ``nominal``
and ``robust`` policies over the paper's grid R = 0, 0.05, ..., 1 with 50 episodes per R, attacked by
the first-order adversary of the shipped nominal teacher's critic, with greedy actions: the paper's
protocol (which uses ``episodes=100``).

The protocol of the robust-RL literature is a few keys away:

- ``attacks=strongest`` (or a list of ``name@target`` entries, :mod:`torchrl_suas.evaluation.suite`)
  evaluates every policy under each attack of the suite, in the same kappa box;
- ``action_modes=[greedy,sampled]`` evaluates the mode of the policy and samples from it (sampled
  actions draw from torch's generator, seeded with the rollout's seed inside ``fork_rng``, so a
  sweep is reproducible whatever the process layout);
- policies of several training seeds (``policies=[robust,robust_seed1,...]``) are pooled per label
  (``robust``), and the statistics resample training seeds and episodes (:mod:`torchrl_suas.analysis`).

Every (R, episode) pair of a sweep is one airspace of a batched rollout (``max_batch`` airspaces per
rollout), with R set per airspace in :class:`~torchrl_suas.transforms.GPSSpoofTransform`. A rollout's
seed is fixed by its place in the grid (``eval_seed`` + offset), so every policy, attack and action
mode meets the same traffic (common random numbers). Baselines (``no_control``, ``random``) ignore
their observation: one rollout of theirs stands for every attack and action mode.

Outputs in the run folder:

- ``episodes.csv`` / ``episodes.json``: one row per (policy, train_seed, R, action_mode, attack,
  episode) with every metric of :mod:`torchrl_suas.envs.metrics`;
- ``strongest.csv``: per (policy, train_seed, R, action_mode), the attack with the most NMAC events
  per episode and that attack's means;
- ``summary.csv`` / ``summary.md``: per (policy, R, action_mode, attack) and for ``attack=strongest``,
  mean / std / s.e. over episodes, IQM and means with 95% bootstrap CIs, and ``completed_fraction``
  (completed flights against the no-control baseline on the same episodes);
- ``improvement.csv``: P(policy has fewer NMAC events than ``nominal``) with its CI, per cell;
- ``fig3_safety_vs_R.png`` and a printed table.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import torch
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from torchrl_suas.analysis.figures import plot_safety_vs_r
from torchrl_suas.analysis.stats import check_unique
from torchrl_suas.analysis.tables import improvements, markdown_table, strongest_rows, summarise, write_csv
from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, RandomPolicy
from torchrl_suas.envs.metrics import METRIC_NAMES
from torchrl_suas.evaluation.suite import AttackSpec, legacy_entry, parse_suite
from torchrl_suas.models.compact import ActiveAgentsPolicy
from torchrl_suas.runs.session import owned_run
from torchrl_suas.runs.config import ConfigError, RecipeConfig, check

BASELINES = ("no_control", "random")
ATTACK_TARGETS = ("teacher", "policy_critic", "policy_actor")
ACTION_MODES = ("greedy", "sampled")
PAPER_GRID = [round(0.05 * i, 2) for i in range(21)]  # Sec. IV-B: R = 0, 0.05, ..., 1
#: The grid and episodes per R of ``reproduce suite=strongest`` (the R values the robustness criteria
#: name): one training seed's five policies under the four attacks of ``attacks=strongest`` and both
#: action modes, estimated at about 36 min on the 2-core reference machine (``bench/suite_cost.py``).
SUITE_GRID = [0.0, 0.15, 0.35, 0.5, 0.95]
SUITE_EPISODES = 16
#: The leading columns of ``episodes.csv`` (every other metric of the env follows).
EPISODE_COLUMNS = ("policy", "train_seed", "R", "action_mode", "attack", "episode", "nmac_events", "min_separation",
                   "nmac_time", "completed_flights", "mean_delay")
STRONGEST_COLUMNS = ("policy", "train_seed", "R", "action_mode", "strongest_attack", "nmac_events", "min_separation",
                     "mean_delay", "completed_flights", "episodes")


@dataclass
class EvalConfig(RecipeConfig):
    policies: list = field(default_factory=lambda: ["nominal", "robust"])  # shipped names, baselines or files
    policy: str = ""  # shorthand for policies=[<policy>], e.g. policy=robust
    labels: list = field(default_factory=list)  # display names (default: the policy strings, shipped _seed<k> cut)
    episodes: int = 50  # per R; the paper's protocol is 100
    corruption_probs: list = field(default_factory=lambda: list(PAPER_GRID))
    attacks: Any = field(default_factory=list)  # a suite name (strongest) or [name@target, ...]; empty: attack@attack_target
    attack: str = "first_order"
    attack_target: str = "teacher"  # whose gradient: teacher (paper) | policy_critic | policy_actor
    teacher: str = "nominal"  # checkpoint (or shipped name) whose critic drives the teacher attacks
    action_modes: list = field(default_factory=list)  # greedy | sampled; empty: [greedy], or [sampled] with greedy=false
    greedy: bool = True
    max_batch: int = 1050
    eval_seed: int = 20_000
    bootstrap_reps: int = 2000  # replicates of every bootstrap CI
    plot: bool = True
    workers: int = 0  # processes running the batched rollouts in parallel; 0: up to the CPU count

    def __post_init__(self):
        super().__post_init__()
        if self.policy:
            self.policies = [self.policy]
        check(len(self.policies) > 0, "policies", "a non-empty list", self.policies)
        check(self.episodes >= 1, "episodes", ">= 1", self.episodes)
        check(len(self.corruption_probs) > 0 and all(_is_prob(r) for r in self.corruption_probs)
              and len({float(r) for r in self.corruption_probs}) == len(self.corruption_probs),
              "corruption_probs", "a non-empty list of distinct values in [0, 1]", self.corruption_probs)
        check(self.attack_target in ATTACK_TARGETS, "attack_target", f"one of {ATTACK_TARGETS}", self.attack_target)
        check(self.max_batch >= 1, "max_batch", ">= 1", self.max_batch)
        check(self.workers >= 0, "workers", ">= 0 (0: automatic)", self.workers)
        check(self.bootstrap_reps >= 100, "bootstrap_reps", ">= 100", self.bootstrap_reps)
        check(not self.labels or len(self.labels) == len(self.policies), "labels",
              f"empty or one label per policy ({len(self.policies)})", self.labels)
        for p in self.policies:
            check(p in BASELINES or Path(str(p)).is_file() or _is_shipped(str(p)), "policies",
                  f"baseline names {BASELINES}, shipped policy names or existing checkpoint files", p)
        check(not self.teacher or Path(self.teacher).is_file() or _is_shipped(self.teacher), "teacher",
              "empty, a shipped policy name or an existing checkpoint file", self.teacher)
        legacy = (self.attack, self.attack_target) != ("first_order", "teacher")
        check(not (self.attacks and legacy), "attacks", "given without attack/attack_target (use one or the other)",
              self.attacks)
        entries = self.attacks if self.attacks else [legacy_entry(self.attack, self.attack_target)]
        if not isinstance(entries, str):
            entries = [str(e) for e in entries]
        try:
            self.attacks = [spec.label for spec in parse_suite(entries)]
        except ValueError as err:
            raise ConfigError(f"{'attacks' if self.attacks else 'attack'}: {err}") from None
        self.action_modes = [str(m) for m in self.action_modes] or ["greedy" if self.greedy else "sampled"]
        check(all(m in ACTION_MODES for m in self.action_modes) and len(set(self.action_modes)) == len(self.action_modes),
              "action_modes", f"distinct values of {ACTION_MODES}", self.action_modes)
        uses_teacher = any(s.target == "teacher" for s in self.suite())
        check(not (uses_teacher and any(float(r) > 0 for r in self.corruption_probs)) or bool(self.teacher), "teacher",
              "set (e.g. teacher=nominal) for the teacher attacks at R > 0", self.teacher)
        from torchrl_suas.models.loading import check_loadable

        for p in self.policies:
            if p not in BASELINES:
                check_loadable(_checkpoint_path(str(p)), self.scenario(), "policies")
        if self.teacher and uses_teacher:
            check_loadable(_checkpoint_path(self.teacher), self.scenario(), "teacher")
        cells = self.policy_cells()
        duplicate = next((c for c in cells if cells.count(c) > 1), None)
        check(duplicate is None, "policies", "distinct (label, training seed) pairs: a duplicate would count one "
              f"training run twice; {duplicate} appears twice", self.policies)

    def policy_cells(self) -> list[tuple[str, int | None]]:
        """``(label, training seed)`` of every policy."""
        labels = self.labels or [None] * len(self.policies)
        found = [provenance(str(p)) for p in self.policies]
        return [(str(label or default), seed) for (default, seed), label in zip(found, labels)]

    def cells(self) -> list[tuple[str, str]]:
        """The (action mode, attack) cells of every trained policy; a baseline's single rollout
        stands for all of them (it ignores its observation), so only its first cell is run."""
        return [(m, a) for m in self.action_modes for a in self.attacks]

    def suite(self) -> list[AttackSpec]:
        return parse_suite(self.attacks)


def _is_prob(value) -> bool:
    try:
        return 0.0 <= float(value) <= 1.0
    except (TypeError, ValueError):
        return False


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


def provenance(name: str) -> tuple[str, int | None]:
    """``(default label, training seed)`` of a policy string: a shipped ``<variant>_seed<k>`` is
    labelled ``<variant>``; the seed is the one its training config records (None for baselines)."""
    if name in BASELINES:
        return name, None
    from torchrl_suas.pretrained import info, shipped_path

    shipped = name if not Path(name).is_file() else Path(name).stem
    if shipped_path(shipped) is not None and (shipped == name or Path(name).resolve() == shipped_path(shipped)):
        seed = int(info(shipped)["config"]["seed"])
        return (re.sub(rf"_seed{seed}$", "", name) if shipped == name else name), seed
    from torchrl_suas.io.checkpoint import load_checkpoint

    config = load_checkpoint(name)["state"].get("config") or {}
    return name, int(config["seed"]) if "seed" in config else None


def load_policy(name: str, env: AirspaceEnv, seed: int):
    """``(policy module, actor-critic or None)`` for a baseline name or a trained checkpoint."""
    if name == "no_control":
        return NoControlPolicy(), None
    if name == "random":
        return RandomPolicy(seed=seed), None
    from torchrl_suas.models.loading import load_actor_critic

    model = load_actor_critic(_checkpoint_path(name), env, device=env.device)
    return ActiveAgentsPolicy(model.policy), model


def _attack_transform(cfg: EvalConfig, spec: AttackSpec, model, env: AirspaceEnv, probs: torch.Tensor, seed: int):
    """The GPS corruption transform of suite entry ``spec`` for one batched rollout (None when every R is 0)."""
    if not (probs > 0).any():
        return None
    from torchrl_suas.transforms import GPSSpoofTransform

    teacher = None
    if spec.target == "teacher":
        from torchrl_suas.models.loading import load_actor_critic

        teacher = load_actor_critic(_checkpoint_path(cfg.teacher), env, device=env.device)
    critic, attack = spec.build(model=model, teacher=teacher)
    # evaluation needs Xi only where an agent is corrupted (adv_for_all=False: ~R of the cost)
    return GPSSpoofTransform(critic, corruption_prob=probs, attack=attack, seed=seed, adv_for_all=False)


def _run_batch(cfg: EvalConfig, name: str, probs: torch.Tensor, seed: int, device, spec: AttackSpec,
               mode: str, on_steps: Callable[[int], None] | None = None) -> dict[str, torch.Tensor]:
    """One batched rollout of whole episodes; returns the final episode metrics ``[B]`` per name.
    ``on_steps(k)`` is called every ``PROGRESS_STEPS`` steps with the episode-steps done since."""
    base = AirspaceEnv(cfg.scenario(), batch_size=[len(probs)], device=device, seed=seed)
    policy, model = load_policy(name, base, seed)
    transform = _attack_transform(cfg, spec, model, base, probs.to(device), seed) if model is not None else None
    env = TransformedEnv(base, transform) if transform is not None else base
    exploration = ExplorationType.DETERMINISTIC if mode == "greedy" else ExplorationType.RANDOM
    devices = [device] if torch.device(device).type == "cuda" else []
    with torch.no_grad(), set_exploration_type(exploration), torch.random.fork_rng(devices=devices):
        torch.manual_seed(seed)
        td = env.reset()
        reported = 0
        for t in range(1, base.config.horizon + 1):
            td = env.step(policy(td))
            metrics = td.get(("next", "episode"))
            td = step_mdp(td, exclude_action=False)
            if on_steps is not None and (t % PROGRESS_STEPS == 0 or t == base.config.horizon):
                on_steps(len(probs) * (t - reported))
                reported = t
    return {k: metrics.get(k).cpu() for k in METRIC_NAMES}


def rollout_chunks(cfg: EvalConfig) -> list[tuple[int, list[tuple[float, int]]]]:
    """The sweep's ``(R, episode)`` pairs in batched rollouts of ``max_batch``: ``(start, pairs)``
    each, where ``start`` (the offset of the chunk) seeds that rollout."""
    pairs = [(float(r), e) for r in cfg.corruption_probs for e in range(cfg.episodes)]
    return [(start, pairs[start:start + cfg.max_batch]) for start in range(0, len(pairs), cfg.max_batch)]


def evaluate_chunk(cfg: EvalConfig, name: str, label: str, train_seed, mode: str, attack: str, start: int,
                   chunk: list, device, on_steps: Callable[[int], None] | None = None) -> list[dict]:
    """Per-episode rows of one batched rollout (seed ``eval_seed + start``) of policy ``name``
    under suite entry ``attack`` with actions ``mode``. A baseline's rows stand for every entry
    and mode (it ignores its observation)."""
    probs = torch.tensor([r for r, _ in chunk])
    spec = next(s for s in cfg.suite() if s.label == attack)
    metrics = _run_batch(cfg, name, probs, seed=cfg.eval_seed + start, device=device, spec=spec, mode=mode,
                         on_steps=on_steps)
    cells = cfg.cells() if name in BASELINES else [(mode, attack)]
    return [{"policy": label, "train_seed": train_seed, "R": r, "action_mode": m, "attack": a, "episode": e,
             **{k: float(v[i]) for k, v in metrics.items()}}
            for m, a in cells for i, (r, e) in enumerate(chunk)]


def _tasks(cfg: EvalConfig) -> list[tuple]:
    """Every batched rollout of the sweep: (name, label, train_seed, mode, attack, start, chunk)."""
    tasks = []
    for name, (label, train_seed) in zip(cfg.policies, cfg.policy_cells()):
        cells = cfg.cells()[:1] if name in BASELINES else cfg.cells()
        tasks += [(str(name), label, train_seed, m, a, start, chunk)
                  for m, a in cells for start, chunk in rollout_chunks(cfg)]
    return tasks


def _workers(cfg: EvalConfig, tasks: int) -> int:
    """How many evaluation processes: ``cfg.workers``, or one per rollout up to the CPU count."""
    if cfg.device != "cpu":
        return 1
    return max(1, min(cfg.workers or os.cpu_count() or 1, tasks))


#: Steps between two progress updates inside a batched rollout.
PROGRESS_STEPS = 20
#: Episode-steps done by the rollouts of a worker process (shared with the parent's progress bar).
_STEPS_DONE = None


class Interrupted(KeyboardInterrupt):
    """SIGINT during the sweep: ``rows`` holds the rollouts that had finished (``done`` of ``total``)."""

    def __init__(self, rows: list[dict], done: int, total: int):
        super().__init__(f"interrupted after {done} of {total} rollouts")
        self.rows, self.done, self.total = rows, done, total


def _init_worker(counter) -> None:
    global _STEPS_DONE
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C goes to the parent, which stops the pool
    _STEPS_DONE = counter


def _count_steps(k: int) -> None:
    with _STEPS_DONE.get_lock():
        _STEPS_DONE.value += k


def _evaluate_in_worker(cfg: EvalConfig, threads: int, *task) -> list[dict]:
    torch.set_num_threads(threads)
    return evaluate_chunk(cfg, *task, device=torch.device(cfg.device), on_steps=_count_steps)


def _evaluate_all(cfg: EvalConfig, tasks: list[tuple], bar, sink: Callable[[list[dict]], None]) -> list[dict]:
    """Rows of every task, in task order. Every batched rollout is independent and seeded by its
    chunk, so with several workers the rollouts are spread over processes with a share of the
    threads each; the rows are the same as the serial ones. ``bar`` counts episode-steps; each
    finished rollout's rows go to ``sink`` at once. SIGINT raises :class:`Interrupted` with the rows
    of the rollouts that finished."""
    workers = _workers(cfg, len(tasks))
    done: dict[int, list[dict]] = {}

    def finished() -> list[dict]:
        return [row for i in sorted(done) for row in done[i]]

    if workers == 1:
        try:
            for i, task in enumerate(tasks):
                bar.set_postfix_str(f"{task[1]} {task[3]} {task[4]}")
                done[i] = evaluate_chunk(cfg, *task, device=torch.device(cfg.device), on_steps=bar.update)
                sink(done[i])
        except KeyboardInterrupt:
            raise Interrupted(finished(), len(done), len(tasks)) from None
        return finished()
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    threads = max(1, (cfg.threads or torch.get_num_threads()) // workers)
    bar.set_postfix_str(f"{len(tasks)} rollouts in {workers} processes")
    context = multiprocessing.get_context("spawn")
    counter = context.Value("q", 0)
    pool = ProcessPoolExecutor(workers, mp_context=context, initializer=_init_worker, initargs=(counter,))
    try:
        futures = {pool.submit(_evaluate_in_worker, cfg, threads, *task): i for i, task in enumerate(tasks)}
        pending = set(futures)
        while pending:
            ready, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
            for future in ready:
                done[futures[future]] = future.result()
                sink(done[futures[future]])
            bar.update(counter.value - bar.n)
    except KeyboardInterrupt:
        for process in list(getattr(pool, "_processes", {}).values()):
            process.terminate()
        pool.shutdown(wait=False, cancel_futures=True)
        raise Interrupted(finished(), len(done), len(tasks)) from None
    except BaseException:  # a failed rollout: the pending ones are not run
        pool.shutdown(cancel_futures=True)
        raise
    pool.shutdown()
    return finished()


def _efficiency(cfg: EvalConfig, summary: list[dict]) -> None:
    """Add ``completed_fraction``: mean completed flights over the no-control baseline's mean on
    the same episodes (its rollouts are run here when ``no_control`` is not among the policies)."""
    reference = [s for s in summary if s["policy"] == "no_control"]
    if not reference:
        rows = []
        for start, chunk in rollout_chunks(cfg):
            rows += evaluate_chunk(cfg, "no_control", "no_control", None, cfg.action_modes[0], cfg.attacks[0], start,
                                   chunk, torch.device(cfg.device))
        reference = summarise(rows)
    base = {round(s["R"], 6): s["completed_flights_mean"] for s in reference}
    for s in summary:
        ref = base.get(round(s["R"], 6), math.nan)
        s["completed_fraction"] = s["completed_flights_mean"] / ref if ref else math.nan


def _write_episodes(run_dir: Path, rows: list[dict]) -> None:
    """``episodes.csv``: the :data:`EPISODE_COLUMNS` first, then every other metric of the env."""
    write_csv(run_dir / "episodes.csv", rows, [*EPISODE_COLUMNS, *(k for k in METRIC_NAMES if k not in EPISODE_COLUMNS)])


def run(cfg: EvalConfig) -> dict:
    tasks = _tasks(cfg)
    with owned_run(cfg, "evaluate") as run_dir:
        return _run_in(cfg, tasks, run_dir)


def _run_in(cfg: EvalConfig, tasks: list[tuple], run_dir: Path) -> dict:
    from tqdm.auto import tqdm

    partial = run_dir / "episodes.partial.jsonl"  # every finished rollout at once (survives a kill)

    def sink(rows: list[dict]) -> None:
        with partial.open("a") as f:
            f.writelines(json.dumps(r) + "\n" for r in rows)

    horizon = cfg.scenario().horizon
    total = sum(len(t[-1]) for t in tasks) * horizon
    with tqdm(total=total, desc="evaluate (episode-steps)", unit_scale=True, disable=not cfg.progress) as bar:
        try:
            rows = _evaluate_all(cfg, tasks, bar, sink)
        except Interrupted as stop:
            _write_episodes(run_dir, stop.rows)
            partial.unlink(missing_ok=True)
            print(f"evaluate: interrupted; kept the {stop.done} of {stop.total} rollouts that had finished "
                  f"({len(stop.rows)} episode rows) in {run_dir / 'episodes.csv'}", file=sys.stderr)
            raise
        check_unique(rows)
        table, chosen = strongest_rows(rows, cfg.attacks)
        cells = rows + (chosen if len(cfg.attacks) > 1 else [])
        summary = summarise(cells, ci=True, reps=cfg.bootstrap_reps)
        _efficiency(cfg, summary)
    _write_episodes(run_dir, rows)
    (run_dir / "episodes.json").write_text(json.dumps(rows, indent=1))
    partial.unlink(missing_ok=True)
    write_csv(run_dir / "strongest.csv", table, STRONGEST_COLUMNS)
    write_csv(run_dir / "summary.csv", summary)
    improvement = improvements(cells, reps=max(100, cfg.bootstrap_reps // 2))
    if improvement:
        write_csv(run_dir / "improvement.csv", improvement)
    shown = [s for s in summary if len(cfg.attacks) == 1 or s["attack"] == "strongest"]
    text = markdown_table(shown)
    (run_dir / "summary.md").write_text(markdown_table(summary) + "\n")
    if cfg.plot:
        labelled = [dict(s, line=f"{s['policy']} ({s['action_mode']})" if len(cfg.action_modes) > 1 else s["policy"])
                    for s in shown]
        plot_safety_vs_r(labelled, run_dir / "fig3_safety_vs_R.png", label_key="line",
                         title="Safety under GPS corruption" + (" (strongest attack)" if len(cfg.attacks) > 1 else ""))
    print(text)
    print(f"\nresults in {run_dir}")
    return {"run_dir": str(run_dir), "summary": summary, "strongest": table}
