"""Masked multi-agent GAE: advantages and value targets of active aircraft only.

The collector batch is ``[B, T]`` with per-aircraft entries ``[B, T, N]`` under ``"agents"``; a slot
is padded (``("agents", "mask")`` False) when no aircraft occupies it. Values are computed on active
rows only and are zero on padded slots, so nothing a padded slot holds reaches an active aircraft's
advantage (``eq:robust_value_loss`` and PPO's surrogate then see only real aircraft).
"""

from __future__ import annotations

from typing import Sequence

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.modules import ValueNorm
from torchrl.objectives.value import GAE

from torchrl_suas.envs.keys import ADVANTAGE_KEY, AGENTS, EMBEDDING_KEY, MASK_KEY

__all__ = ["compute_advantages", "active_rows", "normalize_advantage", "prepare_batch"]


@torch.no_grad()
def _masked_values(critic, agents: TensorDictBase, mask: torch.Tensor, value_key) -> torch.Tensor:
    """``V`` of the rows of ``agents [*lead]`` where ``mask [*lead]``; zeros elsewhere. ``[*lead, 1]``."""
    in_keys = []
    for key in critic.in_keys:
        if not (isinstance(key, tuple) and key[0] == AGENTS):
            raise ValueError(f"critic input {key!r} is not under {AGENTS!r}")
        in_keys.append(key[1:] if len(key) > 2 else key[1])
    sub = agents.select(*in_keys)
    sub.names = None
    sub = sub[mask]
    out = critic(TensorDict({AGENTS: sub}, batch_size=sub.batch_size))
    value = out.get(value_key)
    full = torch.zeros(*mask.shape, value.shape[-1], dtype=value.dtype, device=value.device)
    full[mask] = value
    return full


def compute_advantages(data: TensorDictBase, critic, gae: GAE, mask_key=MASK_KEY,
                       value_norm: ValueNorm | None = None) -> TensorDictBase:
    """GAE on the ``[B, T]`` collector batch (per-agent ``[B, T, N, 1]`` signals), in place.

    Values are computed on active aircraft only (``mask_key`` for ``V(s_t)``, the next mask for
    ``V(s_{t+1})``) and are zero on padded slots, so whatever a padded slot holds cannot reach an
    active aircraft's advantage: an aircraft's trajectory is cut by its per-agent ``terminated`` on
    arrival, and a new aircraft in a slot starts at a row whose predecessor is padded.

    With ``value_norm`` the critic's outputs are denormalised for GAE; the normaliser is then
    updated with the active aircraft's value targets, and the stored targets (and values) are
    normalised, i.e. in the critic's output space, for the value loss.
    """
    value_key = gae.tensor_keys.value
    agents = data.get(AGENTS)
    mask = agents.get(mask_key[1:])
    value = _masked_values(critic, agents, mask, value_key)
    # padded slots' rewards are zeroed, so that no non-finite garbage enters the GAE recursion
    reward_key = ("next",) + tuple(gae.tensor_keys.reward)
    reward = data.get(reward_key)
    data.set(reward_key, torch.where(mask.reshape(*mask.shape, *[1] * (reward.ndim - mask.ndim)), reward,
                                     torch.zeros((), dtype=reward.dtype, device=reward.device)))
    next_agents = data.get(("next", AGENTS))
    next_mask = next_agents.get(mask_key[1:])
    next_value = _masked_values(critic, next_agents, next_mask, value_key)
    if value_norm is not None:
        value = _denormalize(value_norm, value, mask)
        next_value = _denormalize(value_norm, next_value, next_mask)
    data.set(value_key, value)
    data.set(("next",) + tuple(value_key), next_value)
    with torch.no_grad():
        gae(data)
        if value_norm is not None:
            target_key = gae.tensor_keys.value_target
            target = data.get(target_key)
            value_norm.update(target[mask])
            data.set(target_key, value_norm.normalize(target))
            data.set(value_key, value_norm.normalize(value))
    return data


def _denormalize(value_norm: ValueNorm, value: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    m = mask.unsqueeze(-1)
    return torch.where(m, value_norm.denormalize(value), torch.zeros((), dtype=value.dtype, device=value.device))


def active_rows(data: TensorDictBase, mask_key=MASK_KEY, exclude: Sequence[str] = (EMBEDDING_KEY[-1],)) -> TensorDict:
    """Flatten ``data[AGENTS]`` ``[B, T, N]`` to agent rows and keep the active ones: ``[M]``.

    The result is ``{"agents": <rows>}`` so the policy and loss keys stay ``("agents", ...)``; every
    entry under ``"agents"`` is kept (e.g. a transform's clean/adversarial observations).
    """
    agents = data.get(AGENTS).exclude(*exclude)
    agents.names = None
    flat = agents.reshape(-1)
    rows = flat[flat.get(mask_key[1:])]
    return TensorDict({AGENTS: rows}, batch_size=rows.batch_size, device=rows.device)


def normalize_advantage(rows: TensorDictBase, key=ADVANTAGE_KEY, eps: float = 1e-8) -> None:
    """Standardise the advantages of ``rows`` (active aircraft only) in place."""
    adv = rows.get(key)
    if adv.numel() > 1:
        rows.set(key, (adv - adv.mean()) / (adv.std(correction=0) + eps))


def prepare_batch(data: TensorDictBase, critic, gae: GAE, mask_key=MASK_KEY,
                  value_norm: ValueNorm | None = None, normalize: bool = True) -> TensorDict:
    """GAE on the collector batch, then the active agent rows (advantages standardised if ``normalize``)."""
    compute_advantages(data, critic, gae, mask_key, value_norm)
    rows = active_rows(data, mask_key)
    if normalize:
        normalize_advantage(rows)
    return rows
