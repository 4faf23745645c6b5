"""Pretrained policies shipped with the package (``torchrl-suas evaluate policies=[nominal,robust]``).

Each policy ``<name>`` is two files in this folder:

- ``<name>.pt``: a checkpoint holding only the actor-critic weights and its architecture
  (:func:`load` or :func:`torchrl_suas.models.loading.load_actor_critic`, ``weights_only=True``);
- ``<name>.json``: the resolved training config, the command that produced it, its training summary
  and the greedy actions it takes on ``reference_batch.pt`` (a fixed batch of observations), which
  ``tests/test_pretrained.py`` checks so that a model change that breaks a shipped policy fails CI.

``python tools/ship_policy.py`` writes both from a training run's checkpoint (the package never
writes into its own install folder).

Example:
    >>> from torchrl_suas import pretrained
    >>> model = pretrained.load("nominal")          # a SUASActorCritic for the paper's airspace
    >>> sorted(pretrained.available())[:2]
    ['anchor_only', 'anchor_only_seed1']
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, ScenarioConfig
from torchrl_suas.envs.keys import ACTION_KEY, AGENTS, INTRUDER_MASK_KEY, MASK_KEY, OBS_KEY
from torchrl_suas.io.checkpoint import load_checkpoint, resolve_checkpoint
from torchrl_suas.models.actor_critic import SUASActorCritic
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.io.logs import training_log_summary

__all__ = ["PRETRAINED_DIR", "REFERENCE_BATCH", "REFERENCE_KEYS", "available", "shipped_path", "policy_path",
           "info", "shipped_name", "training_log", "load", "greedy_actions", "no_control_batch", "reference_rows"]

PRETRAINED_DIR = Path(__file__).resolve().parent
REFERENCE_BATCH = PRETRAINED_DIR / "reference_batch.pt"
#: The entries of ``reference_batch.pt`` (the ``("agents", ...)`` leaves a policy reads, and the mask).
REFERENCE_KEYS = ("observation", "intruder_mask", "mask")


def available() -> dict[str, Path]:
    """Shipped policy name -> checkpoint path."""
    return {p.stem: p for p in sorted(PRETRAINED_DIR.glob("*.pt")) if p != REFERENCE_BATCH}


def shipped_path(name: str) -> Path | None:
    return available().get(name)


def policy_path(spec: str | Path) -> Path | None:
    """Where a policy given as a checkpoint file, a run folder (its ``checkpoints/latest.pt``) or a
    shipped name is; ``None`` if it is none of them. A path that exists wins over a shipped name."""
    found = resolve_checkpoint(spec)
    if found is None and isinstance(spec, str) and not Path(spec).exists():
        found = shipped_path(spec)
    return found


def info(name: str) -> dict:
    """The record (``<name>.json``) of shipped policy ``name``."""
    return json.loads((PRETRAINED_DIR / f"{name}.json").read_text())


def shipped_name(checkpoint: str | Path) -> str | None:
    """The shipped policy whose weights file ``checkpoint`` is (it has a ``<name>.json``), else None."""
    path = Path(checkpoint).resolve()
    return path.stem if path.parent == PRETRAINED_DIR and (PRETRAINED_DIR / f"{path.stem}.json").is_file() else None


def training_log(checkpoint: str | Path) -> dict[str, float]:
    """The end-of-training log summary (:func:`~torchrl_suas.io.logs.training_log_summary`) of the run
    that made ``checkpoint``: from ``<name>.json`` for a shipped policy, else from the CSV logs of its
    run folder (``<run>/checkpoints/<file>.pt``, up to the checkpoint's step when the file is there);
    empty if neither has one."""
    name = shipped_name(checkpoint)
    if name is not None:
        return info(name).get("training_log_summary", {})
    path = Path(checkpoint)
    counters = load_checkpoint(path)["state"].get("counters", {}) if path.is_file() else {}
    up_to = counters.get("agent_transitions")
    return training_log_summary(path.resolve().parent.parent, up_to=up_to)


def load(name: str, env=None, device=None) -> SUASActorCritic:
    """Shipped policy ``name`` as a :class:`~torchrl_suas.models.SUASActorCritic` for ``env``
    (default: an ``AirspaceEnv`` of the paper's scenario)."""
    path = shipped_path(name)
    if path is None:
        raise KeyError(f"no shipped policy {name!r}; available: {', '.join(available())}")
    return load_actor_critic(path, env if env is not None else AirspaceEnv(batch_size=[1]), device=device)


def greedy_actions(model, batch: dict) -> list:
    """Greedy actions of ``model`` (a ``SUASActorCritic``) on a reference batch, as nested lists."""
    td = TensorDict({AGENTS: TensorDict({k: batch[k] for k in REFERENCE_KEYS},
                                          batch_size=batch["mask"].shape)}, batch_size=batch["mask"].shape[:1])
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        actions = model.policy(td)[ACTION_KEY]
    return actions.masked_fill(~batch["mask"], -1).tolist()


def no_control_batch(scenario: ScenarioConfig | None = None, seed: int = 0, steps: int = 400) -> dict:
    """A batch laid out like ``reference_batch.pt`` (``observation`` ``[2, N, 1+m, 6]``,
    ``intruder_mask``, ``mask``): no-control traffic of 2 airspaces of ``scenario`` (default: the
    paper's) after ``steps`` steps (at most the horizon minus one), seeded ``seed``."""
    scenario = scenario or ScenarioConfig()
    env = AirspaceEnv(scenario, batch_size=[2], seed=seed)
    td = env.rollout(max(1, min(steps, scenario.horizon - 1)), NoControlPolicy(), break_when_any_done=False)[:, -1]
    return {key[-1]: td.get(("next",) + key).clone() for key in (OBS_KEY, INTRUDER_MASK_KEY, MASK_KEY)}


def reference_rows(scenario: ScenarioConfig | None = None, steps: int = 400,
                   seed: int = 0) -> tuple[torch.Tensor, torch.Tensor]:
    """``(observation [n, 1+m, 6], intruder_mask [n, 1+m])`` of real aircraft, to check an exported actor
    on: the active aircraft of ``reference_batch.pt`` when its ``1+m`` rows fit ``scenario`` (default:
    the paper's), else of :func:`no_control_batch` in ``scenario``."""
    scenario = scenario or ScenarioConfig()
    batch = torch.load(REFERENCE_BATCH, weights_only=True)
    if batch["observation"].shape[-2] != 1 + scenario.max_intruders:
        batch = no_control_batch(scenario, seed=seed, steps=steps)
    mask = batch["mask"]
    return batch["observation"][mask], batch["intruder_mask"][mask]
