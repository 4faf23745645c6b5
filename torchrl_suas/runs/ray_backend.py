"""``backend=ray``: a Ray session for a run, and independent work submitted as Ray tasks.

Ray (the ``[distributed]`` extra) is imported only inside these functions, so the package imports
without it. Ray schedules the tasks (``ray.num_cpus_per_task`` CPUs each); a task whose worker
process dies is rerun by Ray up to ``ray.max_retries`` times.

- :func:`ray_session`: joins the Ray instance this process is already connected to, or starts a
  local one for the run (``ray.address`` empty; no dashboard; shut down after the run), or connects
  to a cluster (``auto``: the one ``ray start`` runs on this machine; ``<host>:<port>``;
  ``ray://<host>:<port>``: Ray Client). An address that does not answer is a
  :class:`~torchrl_suas.runs.config.ConfigError` naming ``ray.address`` (exit 2, one line).
- :func:`submit`: ``fn(*args)`` as a Ray task with ``threads`` torch threads; Ray starts it only
  once every ObjectRef in ``after`` is ready (the dependencies between stages). It returns an
  :class:`ObjectRef` of ``{"result", "wall_s", "pid", "host"}``.
"""

from __future__ import annotations

import contextlib
import functools
import os
import socket
import time
from typing import Any, Callable, Iterator

from torchrl_suas.runs.config import ConfigError, RayConfig, one_line

__all__ = ["ray_session", "backend_session", "submit", "task_threads", "CONNECT_TIMEOUT_S"]

#: Seconds to wait for a ``<host>:<port>`` cluster to accept a TCP connection before refusing it
#: (Ray's own connection attempt to an absent GCS blocks for minutes).
CONNECT_TIMEOUT_S = 5.0


def _check_reachable(address: str) -> None:
    """A ConfigError naming ``ray.address`` unless ``<host>:<port>`` accepts a TCP connection."""
    host, port = address.removeprefix("ray://").rsplit(":", 1)
    try:
        socket.create_connection((host, int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as err:
        raise ConfigError(f"ray.address: no Ray cluster answers at {address} ({err.strerror or err})") from None


@contextlib.contextmanager
def ray_session(cfg: RayConfig) -> Iterator[None]:
    """Ray connected for the block (see the module docstring); a session started here ends with it."""
    import ray

    if ray.is_initialized():  # the caller's session (a test's, a recipe's around its stages)
        yield
        return
    if cfg.address and cfg.address != "auto":
        _check_reachable(cfg.address)
    try:
        if cfg.address:
            ray.init(address=cfg.address, log_to_driver=True)
        else:
            ray.init(address="local", include_dashboard=False, log_to_driver=True)
    except (ConnectionError, ValueError, RuntimeError) as err:
        if ray.is_initialized():
            ray.shutdown()
        raise ConfigError(f"ray.address: cannot connect to Ray at {cfg.address or 'a new local instance'}: "
                          f"{one_line(err)}") from None
    try:
        yield
    finally:
        ray.shutdown()


@contextlib.contextmanager
def backend_session(cfg) -> Iterator[None]:
    """:func:`ray_session` for a config with ``backend=ray`` (nothing otherwise): entered before the
    run folder is claimed, so a bad ``ray.address`` leaves no folder behind."""
    if getattr(cfg, "backend", "local") != "ray":
        yield
        return
    with ray_session(cfg.ray):
        yield


def task_threads(threads: int, cfg: RayConfig) -> int:
    """Torch threads of a Ray task: ``threads`` if set, else the CPUs Ray reserves for it."""
    return threads or max(1, int(cfg.num_cpus_per_task))


def _run(threads: int, fn: Callable, args: tuple, kwargs: dict, *after: Any) -> dict:
    """The body of every task: ``fn(*args, **kwargs)`` with ``threads`` torch threads (``after``:
    the results of the tasks it waited for, unused); an ObjectRef among ``args`` (a config put in the
    object store once) is replaced by its value."""
    import ray
    import torch

    torch.set_num_threads(threads)
    args = tuple(ray.get(a) if isinstance(a, ray.ObjectRef) else a for a in args)
    start = time.perf_counter()
    result = fn(*args, **kwargs)
    return {"result": result, "wall_s": time.perf_counter() - start, "pid": os.getpid(), "host": socket.gethostname()}


@functools.lru_cache(maxsize=None)
def _remote():
    import ray

    return ray.remote(_run)


def submit(fn: Callable, *args, ray_cfg: RayConfig, threads: int, after: tuple = (), **kwargs):
    """``fn(*args, **kwargs)`` as a Ray task (``ray_cfg.num_cpus_per_task`` CPUs, ``ray_cfg.max_retries``
    reruns if its worker dies, not if it raises); starts once every ObjectRef of ``after`` is ready."""
    options = dict(num_cpus=ray_cfg.num_cpus_per_task, max_retries=ray_cfg.max_retries, retry_exceptions=False)
    return _remote().options(**options).remote(threads, fn, args, kwargs, *after)
