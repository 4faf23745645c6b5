"""``collector.backend=ray``: the training data collected by TorchRL's Ray collector.

:func:`make_ray_collector` builds ``Collector(env_factories, policy, backend="ray", sync=True, ...)``
(a :class:`~torchrl.collectors.distributed.RayCollector`) with ``collector.num_collectors`` Ray
actors; the learner (loss, optimiser, GAE, checkpoints) stays in the training process. Each actor
runs an :class:`AirspaceCollector` over its own env of ``num_envs / num_collectors`` airspaces,
built in the actor from the run's env factory: ``AirspaceEnv`` (phase 1) or ``AirspaceEnv`` +
``GPSSpoofTransform`` (phase 2, whose teacher checkpoint is put in Ray's object store once and read
from there by every actor, so the actors need no access to the teacher's file). The policy weights go
to the actors through TorchRL's ``RayWeightSyncScheme`` (``update_policy_weights_()`` before the
first batch and after every update).

The loop (:func:`~torchrl_suas.training.loop.train`) sees a :class:`RayCollectorBatches`: the same
``[num_envs, rollout_steps]`` batches (time dim named ``"time"``), ``set_seed`` / ``reset`` at every
episode boundary, and :meth:`RayCollectorBatches.set_spoof` for the phase-2 curriculum (the envs
live in the actors, so ``ctx.env`` is ``None``).

What is bit-identical. Actor ``k`` gets the env seed ``seed + k`` at construction, the ``k``-th seed
of TorchRL's seed chain at every episode boundary, and seeds its torch RNG (action sampling) with that
seed, as a ``MultiSyncCollector`` worker does; the batches are concatenated in actor order. So
phase 1 with ``collector.backend=ray collector.num_collectors=n`` collects the same data as
``collector_workers=n`` and gives the same checkpoints (``tests/test_ray.py``). Neither equals the
single-process collector (``collector_workers=1``): there the airspaces share one env and action
sampling uses the learner's RNG. Phase 2 has no multi-process local counterpart (``collector_workers``
must be 1 there): with Ray, actor ``k``'s spoofing stream is seeded ``seed + k`` of the curriculum's
per-episode seed, so its runs are reproducible but differ from a single-collector run. As with
``collector_workers > 1``, the actors' RNG states are not in the checkpoints: a resumed run reseeds
them at its first episode boundary (every periodic checkpoint is at one), as the uninterrupted run
does there; no test covers a resume with Ray collectors yet.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import hashlib
import os
import sys
import tempfile
from pathlib import Path

import torch
from torchrl.collectors import Collector
from torchrl.envs.utils import ExplorationType

from torchrl_suas.runs.config import RayConfig
from torchrl_suas.runs.ray_backend import ray_session

__all__ = ["AirspaceCollector", "RayCollectorBatches", "make_ray_collector"]

#: Logical memory Ray reserves for each collector actor.
ACTOR_MEMORY = 1024**3


class AirspaceCollector(Collector):
    """The collector inside each Ray actor: a ``Collector`` whose :meth:`set_seed` also seeds the
    actor's torch RNG (as a ``MultiSyncCollector`` worker does), plus :meth:`set_spoof`."""

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        out = super().set_seed(seed, static_seed=static_seed)
        torch.manual_seed(seed)
        return out

    def __repr__(self) -> str:  # Ray prefixes the actor's log lines with it: one line
        return f"{type(self).__name__}(worker {self.worker_idx})"

    def set_spoof(self, corruption_prob: float, seed: int | None = None) -> None:
        """Set R on the env's ``GPSSpoofTransform`` (and reseed its draws when ``seed`` is given)."""
        transform = self.env.transform
        if seed is not None:
            transform.set_seed(seed)
        transform.corruption_prob = corruption_prob


def _teacher_file(payload: bytes) -> str:
    """The teacher checkpoint's bytes as a file in this machine's temp folder (one per content)."""
    path = Path(tempfile.gettempdir()) / f"torchrl-suas-teacher-{hashlib.sha256(payload).hexdigest()[:16]}.pt"
    if not path.is_file():
        fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "wb") as f:
            f.write(payload)
        os.replace(tmp, path)
    return str(path)


def _actor_env(env_factory, cfg, num_envs: int, seed: int, teacher_ref=None):
    """Build one actor's env; a phase-2 config reads its teacher from Ray's object store."""
    if teacher_ref is not None:
        import ray

        cfg = copy.copy(cfg)  # no re-validation: the driver has checked the config
        cfg.teacher = _teacher_file(ray.get(teacher_ref))
    return env_factory(cfg, num_envs, seed)


class RayCollectorBatches:
    """The loop's view of a RayCollector: ``[num_envs, T]`` batches, seeding, reset, the curriculum's
    R, weight updates and shutdown (which also ends the Ray instance started for the run)."""

    env = None  # the envs live in the Ray actors

    def __init__(self, collector, rollout_steps: int, session: contextlib.ExitStack):
        self.collector, self.rollout_steps, self._session = collector, rollout_steps, session

    def __iter__(self):
        for data in self.collector:  # sync=True: [num_collectors, num_envs / num_collectors, T]
            data = data.reshape(-1, self.rollout_steps)  # actor k's airspaces follow actor k-1's
            data.names = [None, "time"]
            yield data

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        """TorchRL's seed chain over the actors, then a reset (as ``MultiSyncCollector.set_seed``)."""
        out = self.collector.set_seed(seed, static_seed=static_seed)
        self.reset()
        return out

    def reset(self) -> None:
        self.collector.map_fn("reset")

    def set_spoof(self, corruption_prob: float, seed: int | None = None) -> None:
        """R on every actor's transform; actor ``k``'s draws reseeded with ``seed + k``."""
        n = self.collector.num_collectors
        self.collector.map_fn("set_spoof", [(corruption_prob, None if seed is None else seed + k) for k in range(n)])

    def update_policy_weights_(self, *args, **kwargs) -> None:
        self.collector.update_policy_weights_(*args, **kwargs)

    def shutdown(self) -> None:
        try:
            self.collector.shutdown()
        finally:
            self._session.close()


def make_ray_collector(cfg, env_factory, policy) -> RayCollectorBatches:
    """``collector.num_collectors`` Ray actors collecting ``cfg.frames_per_batch`` frames per batch
    together (``sync=True``). Joins the Ray instance running in this process, else starts a local
    one for the run (``RAY_ADDRESS`` set: connects to that cluster instead)."""
    import ray

    session = contextlib.ExitStack()
    session.enter_context(ray_session(RayConfig(address="auto" if os.environ.get("RAY_ADDRESS") else "")))
    try:
        n = cfg.collector.num_collectors
        teacher = getattr(cfg, "teacher_path", None)
        teacher_ref = ray.put(Path(teacher()).read_bytes()) if teacher is not None else None  # shipped once
        factories = [functools.partial(_actor_env, env_factory, cfg, cfg.num_envs // n, cfg.seed + k, teacher_ref)
                     for k in range(n)]
        collector = Collector(
            factories, policy, backend="ray", num_collectors=n, sync=True,
            frames_per_batch=cfg.frames_per_batch, total_frames=sys.maxsize,  # the loop stops on its budget
            exploration_type=ExplorationType.RANDOM, device=cfg.device,
            backend_options={
                "collector_class": AirspaceCollector,
                "collector_kwargs": {"auto_register_policy_transforms": False},
                # CPU-only actors (TorchRL's default asks for 0.2 GPU when CUDA is visible)
                "remote_configs": {"num_cpus": cfg.collector.num_cpus, "num_gpus": 0, "memory": ACTOR_MEMORY},
            })
        collector.update_policy_weights_()  # the actors start from the learner's weights
    except BaseException:
        session.close()
        raise
    return RayCollectorBatches(collector, cfg.rollout_steps, session)
