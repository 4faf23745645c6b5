"""Loading trained actor-critics from checkpoints (public API: :func:`load_actor_critic`).

Every training recipe (``train``, ``robust``) writes checkpoints with
:func:`torchrl_suas.io.checkpoint.save_checkpoint` in one layout:

- ``metadata = {"recipe": <name>, "model": SUASActorCritic.metadata()}``;
- ``state["model"] = SUASActorCritic.operator.state_dict()`` (the shared encoder and both heads),
  plus the recipe's own training state (optimiser, RNG, counters, config).

:func:`load_actor_critic` rebuilds the network from the checkpoint's own architecture metadata,
checks it against the env's observation and action specs, and loads the weights; any problem is a
:class:`~torchrl_suas.io.checkpoint.CheckpointError` that names the file.
"""

from __future__ import annotations

import os
from typing import Any, Mapping

import torch
from torchrl.envs import EnvBase

from torchrl_suas.models.actor_critic import SUASActorCritic, make_actor_critic
from torchrl_suas.models.config import SUASActorCriticConfig
from torchrl_suas.io.checkpoint import (
    CheckpointError,
    check_metadata,
    load_checkpoint,
    load_state_dict_checked,
)

__all__ = ["MODEL_STATE_KEY", "checkpoint_metadata", "load_actor_critic", "model_from_metadata"]

#: Key of the actor-critic ``state_dict`` inside a checkpoint's ``state``.
MODEL_STATE_KEY = "model"


def checkpoint_metadata(ac: SUASActorCritic, recipe: str) -> dict[str, Any]:
    """The ``metadata`` a recipe checkpoint of ``ac`` carries (see the module docstring)."""
    return {"recipe": recipe, "model": ac.metadata()}


def model_from_metadata(metadata: Mapping[str, Any], env: EnvBase, *, device=None,
                        path: str | os.PathLike = "<checkpoint>") -> SUASActorCritic:
    """Build an (untrained) actor-critic for ``env`` with the architecture recorded in ``metadata``."""
    model_meta = metadata.get("model")
    if not isinstance(model_meta, Mapping) or not isinstance(model_meta.get("config"), Mapping):
        raise CheckpointError(f"{path}: no model architecture in the checkpoint metadata "
                              "(not written by a torchrl-suas training recipe?)")
    try:
        config = SUASActorCriticConfig.from_dict(model_meta["config"])
    except (TypeError, ValueError) as err:
        raise CheckpointError(f"{path}: invalid model architecture in the checkpoint: {err}") from None
    try:
        ac = make_actor_critic(env, config=config, device=device)
    except (TypeError, ValueError) as err:
        raise CheckpointError(f"{path}: cannot build the checkpoint's model for this env: {err}") from None
    # n_intruders / n_actions come from the env's specs: they must match the trained network.
    # (the recorded config with the defaults of fields added since, which do not change the network)
    check_metadata({**model_meta, "config": config.to_dict()}, ac.metadata(), path=path)
    return ac


def load_actor_critic(path: str | os.PathLike, env: EnvBase, device=None) -> SUASActorCritic:
    """The trained :class:`SUASActorCritic` of checkpoint ``path``, for ``env``.

    Args:
        path: a checkpoint written by a training recipe (e.g. ``<run_dir>/checkpoints/final.pt``).
        env: the env it will act in (an ``AirspaceEnv``, possibly transformed); its observation and
            action specs must match the trained network (same ``max_intruders``, 3 actions).
        device: where to put the parameters (default: the env's device).

    Raises:
        CheckpointError: missing, truncated or corrupt file, not a recipe checkpoint, architecture
            not matching ``env``, or weights not matching the architecture.

    The returned ``policy`` samples under ``ExplorationType.RANDOM`` and is greedy (the mode) under
    ``set_exploration_type(ExplorationType.DETERMINISTIC)``.
    """
    payload = load_checkpoint(path, map_location="cpu")
    ac = model_from_metadata(payload["metadata"], env, device=device, path=path)
    state = payload["state"].get(MODEL_STATE_KEY)
    if state is None:
        raise CheckpointError(f"{path}: checkpoint holds no {MODEL_STATE_KEY!r} state")
    target = next(ac.operator.parameters()).device
    state = {k: v.to(target) if isinstance(v, torch.Tensor) else v for k, v in state.items()}
    load_state_dict_checked(ac.operator, state, name=MODEL_STATE_KEY, path=path)
    ac.operator.eval()
    return ac
