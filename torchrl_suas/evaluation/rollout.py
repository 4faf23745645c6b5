"""One seeded rollout of a (possibly transformed) airspace under a policy: the evaluation's unit.

:func:`rollout` runs every airspace of a batched :class:`~torchrl_suas.envs.AirspaceEnv` (or a
``TransformedEnv`` over one, e.g. with a :class:`~torchrl_suas.transforms.GPSSpoofTransform`) for a
number of steps (default: the scenario's horizon) under one exploration type, inside
``torch.random.fork_rng`` seeded with ``seed``: sampled actions draw from torch's global generator,
so the same seed gives the same flights whatever ran before in the process, and the caller's global
RNG state is left as it was. The draws are taken for the active aircraft of the whole batch
(:class:`~torchrl_suas.models.compact.ActiveAgentsPolicy`), so one airspace's sampled actions depend
on the other airspaces of the batch; the traffic (the env's own generator) does not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import torch
from tensordict import TensorDictBase
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from torchrl_suas.envs.metrics import METRIC_NAMES

__all__ = ["PROGRESS_STEPS", "Rollout", "rollout"]

#: Steps between two progress updates inside a rollout.
PROGRESS_STEPS = 20


@dataclass
class Rollout:
    """What :func:`rollout` returns: the episode metrics ``[B]`` per name of
    :data:`~torchrl_suas.envs.metrics.METRIC_NAMES` after the last step (on the CPU; empty after
    zero steps), and the last tensordict (after ``step_mdp``: the state the next step would act on)."""

    metrics: dict[str, torch.Tensor]
    td: TensorDictBase


def rollout(env: EnvBase, policy: Callable[[TensorDictBase], TensorDictBase], seed: int,
            exploration: ExplorationType = ExplorationType.DETERMINISTIC, steps: int | None = None,
            on_steps: Callable[[int], None] | None = None) -> Rollout:
    """Reset ``env`` and step it ``steps`` times (default: the airspace's horizon) with ``policy``.

    Args:
        env: an ``AirspaceEnv`` or a ``TransformedEnv`` over one (batch size ``[B]``).
        policy: maps the tensordict to act on to the same tensordict with the action set.
        seed: seeds torch's global generator (and the CUDA one of ``env``'s device) inside ``fork_rng``.
        exploration: ``DETERMINISTIC`` (greedy actions) or ``RANDOM`` (sampled).
        steps: how many steps; ``None``: ``config.horizon`` of the underlying airspace.
        on_steps: called every :data:`PROGRESS_STEPS` steps and after the last one with the
            episode-steps done since the previous call (``B`` per step).
    """
    airspace = getattr(env, "base_env", env)
    steps = airspace.config.horizon if steps is None else steps
    batch = env.batch_size.numel()
    devices = [env.device] if env.device is not None and torch.device(env.device).type == "cuda" else []
    metrics = None
    with torch.no_grad(), set_exploration_type(exploration), torch.random.fork_rng(devices=devices):
        torch.manual_seed(seed)
        td = env.reset()
        reported = 0
        for t in range(1, steps + 1):
            td = env.step(policy(td))
            metrics = td.get(("next", "episode"))
            td = step_mdp(td, exclude_action=False)
            if on_steps is not None and (t % PROGRESS_STEPS == 0 or t == steps):
                on_steps(batch * (t - reported))
                reported = t
    return Rollout({} if metrics is None else {k: metrics.get(k).cpu() for k in METRIC_NAMES}, td)
