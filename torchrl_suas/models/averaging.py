"""Weight averaging of one training run's checkpoints (stochastic weight averaging, SWA).

Along a run the safety under attack swings from checkpoint to checkpoint (``docs/training-dynamics.md``):
the last iterate is one noisy point of the trajectory. SWA (Izmailov et al., 2018, "Averaging Weights
Leads to Wider Optima and Better Generalization"; for RL, Nikishin et al., 2018) ships instead the
uniform average of the weights of the checkpoints of the run's tail, all written at the same constant
learning rate:

    theta_SWA = (1 / n) * sum_{i=1..n} theta_i

computed with ``torch.optim.swa_utils.get_swa_multi_avg_fn`` (the running mean
theta <- theta + (theta_i - theta) / i). Unlike checkpoint selection
(:mod:`torchrl_suas.evaluation.selection`) it needs no validation traffic. The averaged network is
both the policy and the critic of the white-box attack ``first_order@policy_critic``.

:func:`tail_checkpoints` applies the window rule, :func:`average_checkpoints` writes a checkpoint that
:func:`~torchrl_suas.models.loading.load_actor_critic` and ``tools/ship_policy.py`` read.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import torch
from torch.optim.swa_utils import get_swa_multi_avg_fn

from torchrl_suas.io.checkpoint import CheckpointError, check_metadata, load_checkpoint, save_checkpoint
from torchrl_suas.models.loading import MODEL_STATE_KEY

__all__ = ["tail_checkpoints", "average_state_dicts", "average_checkpoints"]


def tail_checkpoints(found: Sequence[tuple[int, Path]], fraction: float = 0.5) -> list[tuple[int, Path]]:
    """The checkpoints of the last ``fraction`` of a run: those ``(iteration, path)`` of ``found``
    (e.g. :func:`~torchrl_suas.io.checkpoint.run_checkpoints`) with
    ``iteration >= (1 - fraction) * last iteration``.

    >>> tail_checkpoints([(10, "a"), (40, "b"), (50, "c"), (80, "d"), (83, "e")])
    [(50, 'c'), (80, 'd'), (83, 'e')]
    """
    if not 0 < fraction <= 1:
        raise ValueError(f"fraction must be in (0, 1], got {fraction}")
    if not found:
        raise ValueError("no checkpoints")
    last = max(i for i, _ in found)
    return [(i, p) for i, p in found if i >= (1 - fraction) * last]


def average_state_dicts(states: Sequence[dict[str, torch.Tensor]]) -> dict[str, torch.Tensor]:
    """The uniform average of ``states`` (state dicts of one architecture), entry by entry.

    Floating-point entries are averaged; any other entry (an integer counter) must be equal in all.

    >>> a, b = {"w": torch.tensor([0.0, 2.0])}, {"w": torch.tensor([1.0, 6.0])}
    >>> average_state_dicts([a, b, b])["w"]
    tensor([0.6667, 4.6667])
    """
    if not states:
        raise ValueError("no state dicts to average")
    keys = list(states[0])
    for i, state in enumerate(states[1:], 1):
        if list(state) != keys:
            raise ValueError(f"state dict {i} has keys {sorted(set(state) ^ set(keys))} that state dict 0 "
                             "does not share (or the reverse)")
        for k in keys:
            if state[k].shape != states[0][k].shape:
                raise ValueError(f"{k}: shape {tuple(state[k].shape)} in state dict {i}, "
                                 f"{tuple(states[0][k].shape)} in state dict 0")
    floats = [k for k in keys if torch.is_floating_point(states[0][k])]
    for k in keys:
        if k not in floats and not all(torch.equal(s[k], states[0][k]) for s in states):
            raise ValueError(f"{k}: a non-floating entry differs between the state dicts")
    averaged = [states[0][k].detach().clone() for k in floats]
    update = get_swa_multi_avg_fn()
    for n, state in enumerate(states[1:], 1) if floats else ():
        update(averaged, [state[k].to(averaged[j].dtype) for j, k in enumerate(floats)], n)
    out = {k: states[0][k].clone() for k in keys}
    out.update(zip(floats, averaged))
    if not all(torch.isfinite(v).all() for v in averaged):
        raise ValueError("the averaged weights are not finite")
    return out


def average_checkpoints(paths: Sequence[str | os.PathLike], out: str | os.PathLike) -> Path:
    """Write to ``out`` a checkpoint whose model is the average of the models of ``paths``.

    Every checkpoint must carry the same metadata (recipe and architecture). ``out`` keeps the last
    checkpoint's ``counters`` and ``config`` and records the sources under ``state["averaged"]``;
    it holds no optimiser or RNG state, so it is a policy to evaluate or ship, not a run to resume.

    Raises:
        CheckpointError: a source cannot be read, holds no model, or its metadata differs.
        ValueError: no paths, or the models do not share one architecture.
    """
    if not paths:
        raise ValueError("no checkpoints to average")
    payloads = [load_checkpoint(p) for p in paths]
    for path, payload in zip(paths[1:], payloads[1:]):
        check_metadata(payload["metadata"], payloads[0]["metadata"], path=path)
    for path, payload in zip(paths, payloads):
        if MODEL_STATE_KEY not in payload["state"]:
            raise CheckpointError(f"{path}: checkpoint holds no {MODEL_STATE_KEY!r} state")
    last = payloads[-1]["state"]
    state = {MODEL_STATE_KEY: average_state_dicts([p["state"][MODEL_STATE_KEY] for p in payloads]),
             "averaged": {"sources": [str(p) for p in paths],
                          "iterations": [int(p["state"].get("counters", {}).get("iteration", -1)) for p in payloads]}}
    for key in ("counters", "config"):
        if key in last:
            state[key] = last[key]
    return save_checkpoint(out, state, metadata=payloads[0]["metadata"])
