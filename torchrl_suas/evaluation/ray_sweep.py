"""``evaluate backend=ray``: every batched rollout (chunk) of the sweep one Ray task.

A chunk's rows depend only on the config and the chunk (its seed is ``eval_seed`` + its offset), so
the rows are the same as with the local process pool. The config goes to the object store once; each
task returns its rows as a Ray object and the driver writes them (``episodes.partial.jsonl`` as they
arrive, then the sweep's files). The tasks read the policies and the teacher by path: the shipped
policies are in the installed package on every node, a trained checkpoint must be on a filesystem
that every node shares (the run folder of ``reproduce``).
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Callable

import torch

from torchrl_suas.evaluation.config import EvalConfig
from torchrl_suas.evaluation.sweep import Interrupted, evaluate_chunk
from torchrl_suas.runs.ray_backend import ray_session, submit, task_threads

__all__ = ["evaluate_on_ray", "chunk_rows"]


def _absolute(name: str) -> str:
    """A checkpoint file or run folder as an absolute path (a task may run in another working
    directory, or on another node); shipped and baseline names stay names (each node resolves them)."""
    return str(Path(name).resolve()) if name and Path(name).exists() else name


def chunk_rows(cfg: EvalConfig, task: tuple) -> list[dict]:
    """The body of one task: the rows of one batched rollout (``evaluate_chunk``'s arguments)."""
    return evaluate_chunk(cfg, *task, device=torch.device(cfg.device))


def evaluate_on_ray(cfg: EvalConfig, tasks: list[tuple], bar, sink: Callable[[list[dict]], None]) -> list[dict]:
    """Rows of every task, in task order (as :func:`~torchrl_suas.evaluation.sweep.evaluate_all`);
    ``bar`` counts the episode-steps of the finished rollouts. Ctrl-C cancels the remaining tasks and
    raises :class:`~torchrl_suas.evaluation.sweep.Interrupted` with the finished ones' rows."""
    import ray

    with ray_session(cfg.ray):
        horizon = cfg.scenario().horizon
        remote = copy.copy(cfg)  # no re-validation: only paths are made absolute
        remote.teacher = _absolute(cfg.teacher)
        config = ray.put(remote)  # shipped once, resolved in every task
        threads = task_threads(cfg.threads, cfg.ray)
        bar.set_postfix_str(f"{len(tasks)} rollouts as Ray tasks")
        refs = {submit(chunk_rows, config, (_absolute(task[0]), *task[1:]), ray_cfg=cfg.ray, threads=threads): i
                for i, task in enumerate(tasks)}
        done: dict[int, list[dict]] = {}
        pending = list(refs)
        try:
            while pending:
                ready, pending = ray.wait(pending, num_returns=1, timeout=0.5)
                for ref in ready:
                    i = refs[ref]
                    done[i] = ray.get(ref)["result"]  # a failed rollout raises its error here
                    sink(done[i])
                    bar.update(len(tasks[i][-1]) * horizon)
        except KeyboardInterrupt:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise Interrupted([r for i in sorted(done) for r in done[i]], len(done), len(tasks)) from None
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise
        return [row for i in sorted(done) for row in done[i]]
