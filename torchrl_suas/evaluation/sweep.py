"""The evaluation sweep: policies x attacks x action modes x (R, episode), as batched rollouts.

Every (R, episode) pair of a sweep is one airspace of a batched rollout (``max_batch`` airspaces per
rollout, :func:`rollout_chunks`), with R set per airspace in
:class:`~torchrl_suas.transforms.GPSSpoofTransform`. A rollout's seed is fixed by its place in the
grid (``eval_seed`` + offset), so every policy, attack and action mode meets the same traffic
(common random numbers), and the rows do not depend on the process layout (``workers``).
With ``simulator=bluesky`` BlueSky flies the aircraft (:class:`~torchrl_suas.envs.bluesky_env.BlueSkyAirspaceEnv`,
one BlueSky per worker process) and every rollout is one episode, seeded as with ``max_batch=1``:
``simulator=airspace max_batch=1`` meets the same traffic in our simulator.

The steps, composed by :func:`run_evaluation` (what ``torchrl-suas evaluate`` runs):

1. :func:`sweep_tasks`: every batched rollout of the sweep;
2. :func:`run_sweep`: the per-episode rows of all of them (in worker processes, with a progress bar;
   ``episodes.partial.jsonl`` holds every finished rollout at once, Ctrl-C keeps them, and
   ``resume=<run folder>`` runs only the rollouts not in it, :mod:`~torchrl_suas.evaluation.resume`);
3. :func:`analyse`: the strongest attack per cell, the summary with bootstrap CIs and
   ``completed_fraction``, P(improvement) against ``nominal`` (:mod:`torchrl_suas.analysis`);
4. :func:`write_outputs`: ``episodes.csv`` / ``.json``, ``strongest.csv``, ``summary.csv`` / ``.md``,
   ``improvement.csv`` and ``fig3_safety_vs_R.png`` in the run folder.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import signal
import sys
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import torch
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import ExplorationType
from tqdm.auto import tqdm

from torchrl_suas.analysis.figures import plot_safety_vs_r
from torchrl_suas.analysis.stats import check_unique
from torchrl_suas.analysis.tables import improvements, markdown_table, strongest_rows, summarise, write_csv
from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, RandomPolicy
from torchrl_suas.envs.metrics import METRIC_NAMES
from torchrl_suas.evaluation.config import BASELINES, EPISODE_COLUMNS, STRONGEST_COLUMNS, EvalConfig
from torchrl_suas.evaluation.resume import PARTIAL_EPISODES, finished_rollouts, in_task_order
from torchrl_suas.evaluation.rollout import PROGRESS_STEPS, rollout
from torchrl_suas.evaluation.suite import AttackSpec
from torchrl_suas.models.compact import ActiveAgentsPolicy
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.runs.config import checkpoint_path
from torchrl_suas.runs.session import owned_run
from torchrl_suas.transforms import airspace_spoof_transform

__all__ = ["PARTIAL_EPISODES", "PROGRESS_STEPS", "Interrupted", "SweepResults", "add_completed_fraction", "analyse",
           "attack_transform", "evaluate_all", "evaluate_chunk", "load_policy", "make_env", "rollout_batch",
           "rollout_chunks", "run_evaluation", "run_sweep", "sweep_tasks", "write_episodes", "write_outputs"]

def load_policy(name: str, env: AirspaceEnv, seed: int):
    """``(policy module, actor-critic or None)`` for a baseline name or a trained checkpoint."""
    if name == "no_control":
        return NoControlPolicy(), None
    if name == "random":
        return RandomPolicy(seed=seed), None
    model = load_actor_critic(checkpoint_path(name, "policies"), env, device=env.device)
    return ActiveAgentsPolicy(model.policy), model


def attack_transform(cfg: EvalConfig, spec: AttackSpec, model, env: AirspaceEnv, probs: torch.Tensor, seed: int,
                     name: str = ""):
    """The GPS corruption transform of suite entry ``spec`` for one batched rollout of policy ``name``
    (None when every R is 0)."""
    if not (probs > 0).any():
        return None
    teacher = director = None
    if spec.target == "teacher":
        teacher = load_actor_critic(checkpoint_path(cfg.teacher, "teacher"), env, device=env.device)
    if spec.learned:
        director = load_actor_critic(cfg.adversary_of(name), env, device=env.device)
    critic, attack = spec.build(model=model, teacher=teacher, director=director)
    # evaluation needs Xi only where an agent is corrupted (adv_for_all=False: ~R of the cost)
    return airspace_spoof_transform(critic, corruption_prob=probs, attack=attack, seed=seed, adv_for_all=False)


def make_env(cfg: EvalConfig, batch: int, seed: int, device) -> AirspaceEnv:
    """The airspace of one rollout: ``AirspaceEnv`` of ``batch`` airspaces, or with
    ``simulator=bluesky`` a ``BlueSkyAirspaceEnv`` (``batch`` is 1; BlueSky starts once per process)."""
    if cfg.simulator == "bluesky":
        from torchrl_suas.envs.bluesky_env import BlueSkyAirspaceEnv  # BlueSky (GPL-3.0) only when asked for

        return BlueSkyAirspaceEnv(cfg.scenario(), batch_size=[batch], device=device, seed=seed)
    return AirspaceEnv(cfg.scenario(), batch_size=[batch], device=device, seed=seed)


def rollout_batch(cfg: EvalConfig, name: str, probs: torch.Tensor, seed: int, device, spec: AttackSpec,
                  mode: str, on_steps: Callable[[int], None] | None = None) -> dict[str, torch.Tensor]:
    """One batched rollout of whole episodes; returns the final episode metrics ``[B]`` per name.
    ``on_steps(k)`` is called every ``PROGRESS_STEPS`` steps with the episode-steps done since."""
    base = make_env(cfg, len(probs), seed, device)
    policy, model = load_policy(name, base, seed)
    transform = attack_transform(cfg, spec, model, base, probs.to(device), seed, name) if model is not None else None
    env = TransformedEnv(base, transform) if transform is not None else base
    exploration = ExplorationType.DETERMINISTIC if mode == "greedy" else ExplorationType.RANDOM
    return rollout(env, policy, seed, exploration, on_steps=on_steps).metrics


def rollout_chunks(cfg: EvalConfig) -> list[tuple[int, list[tuple[float, int]]]]:
    """The sweep's ``(R, episode)`` pairs in batched rollouts of ``max_batch``: ``(start, pairs)``
    each, where ``start`` (the offset of the chunk) seeds that rollout. With ``simulator=bluesky``
    every rollout is one episode (as with ``max_batch=1``, which gives the same traffic in ours)."""
    pairs = [(float(r), e) for r in cfg.corruption_probs for e in range(cfg.episodes)]
    size = 1 if cfg.simulator == "bluesky" else cfg.max_batch
    return [(start, pairs[start:start + size]) for start in range(0, len(pairs), size)]


def evaluate_chunk(cfg: EvalConfig, name: str, label: str, train_seed, mode: str, attack: str, start: int,
                   chunk: list, device, on_steps: Callable[[int], None] | None = None) -> list[dict]:
    """Per-episode rows of one batched rollout (seed ``eval_seed + start``) of policy ``name``
    under suite entry ``attack`` with actions ``mode``. A baseline's rows stand for every entry
    and mode (it ignores its observation)."""
    probs = torch.tensor([r for r, _ in chunk])
    spec = next(s for s in cfg.suite() if s.label == attack)
    metrics = rollout_batch(cfg, name, probs, seed=cfg.eval_seed + start, device=device, spec=spec, mode=mode,
                            on_steps=on_steps)
    return [{"policy": label, "train_seed": train_seed, "R": r, "action_mode": m, "attack": a, "episode": e,
             **{k: float(v[i]) for k, v in metrics.items()}}
            for m, a in cfg.task_cells(name, mode, attack) for i, (r, e) in enumerate(chunk)]


def sweep_tasks(cfg: EvalConfig) -> list[tuple]:
    """Every batched rollout of the sweep: (name, label, train_seed, mode, attack, start, chunk),
    the arguments of :func:`evaluate_chunk`."""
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


def evaluate_all(cfg: EvalConfig, tasks: list[tuple], bar, sink: Callable[[list[dict]], None]) -> list[dict]:
    """Rows of every task, in task order. Every batched rollout is independent and seeded by its
    chunk, so with several workers the rollouts are spread over processes with a share of the
    threads each; the rows are the same as the serial ones. ``bar`` counts episode-steps; each
    finished rollout's rows go to ``sink`` at once. SIGINT raises :class:`Interrupted` with the rows
    of the rollouts that finished. ``backend=ray``: every rollout a Ray task (:mod:`.ray_sweep`)."""
    if cfg.backend == "ray":
        from torchrl_suas.evaluation.ray_sweep import evaluate_on_ray  # imports Ray

        return evaluate_on_ray(cfg, tasks, bar, sink)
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


def write_episodes(run_dir: Path, rows: list[dict]) -> None:
    """``episodes.csv``: the :data:`EPISODE_COLUMNS` first, then every other metric of the env."""
    write_csv(run_dir / "episodes.csv", rows, [*EPISODE_COLUMNS, *(k for k in METRIC_NAMES if k not in EPISODE_COLUMNS)])


def run_sweep(cfg: EvalConfig, tasks: list[tuple], run_dir: Path) -> list[dict]:
    """The per-episode rows of every task, in task order (:func:`evaluate_all` with a progress bar
    over episode-steps); each finished rollout is appended to :data:`PARTIAL_EPISODES` at once. With
    ``resume``, the rollouts already there are not run again. On Ctrl-C, the finished rollouts' rows
    go to ``episodes.csv`` (the partial file stays, for ``resume``) and :class:`Interrupted` is raised."""
    partial = run_dir / PARTIAL_EPISODES
    done = finished_rollouts(cfg, tasks, run_dir) if cfg.resume else {}
    before = [row for i in sorted(done) for row in done[i]]

    def sink(rows: list[dict]) -> None:
        with partial.open("a") as f:
            f.writelines(json.dumps(r) + "\n" for r in rows)

    horizon = cfg.scenario().horizon
    total = sum(len(t[-1]) for t in tasks) * horizon
    todo = [task for i, task in enumerate(tasks) if i not in done]
    with tqdm(total=total, desc="evaluate (episode-steps)", unit_scale=True, disable=not cfg.progress) as bar:
        bar.update(sum(len(tasks[i][-1]) for i in done) * horizon)
        try:
            rows = evaluate_all(cfg, todo, bar, sink)
        except Interrupted as stop:
            kept = in_task_order(cfg, tasks, before + stop.rows)[1]
            write_episodes(run_dir, kept)
            print(f"evaluate: interrupted; kept the {len(done) + stop.done} of {len(tasks)} rollouts that had finished "
                  f"({len(kept)} episode rows) in {run_dir / 'episodes.csv'}; continue with the same command and "
                  f"resume={run_dir}", file=sys.stderr)
            raise
    return in_task_order(cfg, tasks, before + rows)[1] if done else rows


def add_completed_fraction(cfg: EvalConfig, summary: list[dict]) -> None:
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


@dataclass
class SweepResults:
    """What :func:`analyse` finds: ``strongest.csv`` rows (``table``), the cells the statistics run
    over (the episode rows plus, with several attacks, each cell's strongest attack relabelled
    ``attack="strongest"``), their ``summary`` and P(improvement) against ``nominal``."""

    table: list[dict]
    cells: list[dict]
    summary: list[dict]
    improvement: list[dict]


def analyse(cfg: EvalConfig, rows: list[dict]) -> SweepResults:
    """The statistics of a sweep's episode rows (a duplicate episode row is a ValueError)."""
    check_unique(rows)
    table, chosen = strongest_rows(rows, cfg.attacks)
    cells = rows + (chosen if len(cfg.attacks) > 1 else [])
    summary = summarise(cells, ci=True, reps=cfg.bootstrap_reps)
    add_completed_fraction(cfg, summary)
    return SweepResults(table, cells, summary, improvements(cells, reps=max(100, cfg.bootstrap_reps // 2)))


def write_outputs(cfg: EvalConfig, run_dir: Path, rows: list[dict], results: SweepResults) -> str:
    """Write the sweep's files in ``run_dir`` (and remove :data:`PARTIAL_EPISODES`); returns the
    Markdown table to show (the strongest attack's cells when there are several attacks)."""
    write_episodes(run_dir, rows)
    (run_dir / "episodes.json").write_text(json.dumps(rows, indent=1))
    (run_dir / PARTIAL_EPISODES).unlink(missing_ok=True)
    write_csv(run_dir / "strongest.csv", results.table, STRONGEST_COLUMNS)
    write_csv(run_dir / "summary.csv", results.summary)
    if results.improvement:
        write_csv(run_dir / "improvement.csv", results.improvement)
    shown = [s for s in results.summary if len(cfg.attacks) == 1 or s["attack"] == "strongest"]
    (run_dir / "summary.md").write_text(markdown_table(results.summary) + "\n")
    if cfg.plot:
        labelled = [dict(s, line=f"{s['policy']} ({s['action_mode']})" if len(cfg.action_modes) > 1 else s["policy"])
                    for s in shown]
        plot_safety_vs_r(labelled, run_dir / "fig3_safety_vs_R.png", label_key="line",
                         title="Safety under GPS corruption" + (" (strongest attack)" if len(cfg.attacks) > 1 else ""))
    return markdown_table(shown)


def run_evaluation(cfg: EvalConfig) -> dict:
    """``torchrl-suas evaluate`` (:func:`torchrl_suas.recipes.evaluate.run`): claim the run folder,
    sweep, analyse, write the outputs, print the table.

    Returns ``{"run_dir", "summary", "strongest"}`` (the summary rows and ``strongest.csv``'s rows).
    """
    # every batched rollout of the sweep (each policy's provenance resolved before the run folder is claimed)
    tasks = sweep_tasks(cfg)
    # claims run_dir (continued with resume=), writes config.yaml, seeds torch
    with owned_run(cfg, "evaluate", continues=bool(cfg.resume)) as run_dir:
        # per-episode rows: seeded batched rollouts, in worker processes; Ctrl-C keeps the finished ones
        rows = run_sweep(cfg, tasks, run_dir)
        # strongest attack per cell, summary with bootstrap CIs and completed_fraction, P(improvement)
        results = analyse(cfg, rows)
        print(write_outputs(cfg, run_dir, rows, results))  # episodes / strongest / summary / improvement / Fig. 3
        print(f"\nresults in {run_dir}")
        return {"run_dir": str(run_dir), "summary": results.summary, "strongest": results.table}
