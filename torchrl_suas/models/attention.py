"""Shared observation encoder of the actor-critic (paper Fig. 2, Section III-B).

"Ownship and intruder states are independently encoded through fully connected (FC) layers with
LeakyReLU activations. Intruder embeddings are aggregated via multi-head attention with pooling.
The concatenated representation branches into policy and value heads." (Fig. 2 caption.)

:class:`SUASEncoder` maps the physical observation ``[*B, N, 1+m, 6]`` and its row mask
``[*B, N, 1+m]`` to the shared embedding ``[*B, N, 2 * hidden]`` = ``[ownship embedding,
attention-pooled intruder embedding]``. The policy and value heads are built on it in
:mod:`torchrl_suas.models.actor_critic`.
"""

from __future__ import annotations

import math

import torch
from torch import nn

from torchrl_suas.models.config import SUASActorCriticConfig
from torchrl_suas.models.normalization import N_NORMALIZED_FEATURES, N_RAW_FEATURES, normalize_rows

__all__ = ["fc_leaky_relu", "static_shapes", "MaskedAttentionPooling", "SUASEncoder"]


def fc_leaky_relu(in_features: int, hidden: int, layers: int, negative_slope: float) -> nn.Sequential:
    """``layers`` x (Linear + LeakyReLU), the FC encoder blocks of Fig. 2."""
    modules: list[nn.Module] = []
    for i in range(layers):
        modules += [nn.Linear(in_features if i == 0 else hidden, hidden), nn.LeakyReLU(negative_slope)]
    return nn.Sequential(*modules)


def static_shapes() -> bool:
    """Whether the encoder must avoid data-dependent shapes (``nonzero``): under ``torch.export``
    (the ONNX / ``pt2`` export) and under a functorch transform such as ``torch.vmap`` (TorchRL's
    GAE calls the critic under ``vmap`` over its parameter sets)."""
    return torch.compiler.is_exporting() or torch._C._functorch.peek_interpreter_stack() is not None


class MaskedAttentionPooling(nn.Module):
    """Multi-head attention of the ownship query over intruder embeddings (Fig. 2).

    One query per aircraft (from the ownship embedding) attends over its ``m`` intruder
    embeddings, so the attention output is itself the pooled, permutation-invariant summary of
    the intruders (attention pooling). A learned *null* key/value pair is always attended to:

    - absent intruders get weight exactly 0 (their logits are ``-inf``), so the output does not
      depend on padded rows;
    - with no intruder in range, all weight goes to the null slot and the output is the finite,
      learned "empty airspace" vector (plain masked softmax would give NaN there);
    - with intruders, the null slot lets the attention down-weight all of them at once.

    Shapes: ``query [M, E]``, ``keys [M, m, E]``, ``mask [M, m]`` (True = real) -> ``[M, E]``.
    With ``index=(i, j)`` (``mask.nonzero(as_tuple=True)``), ``keys`` holds the real rows only,
    packed ``[P, E]`` (row ``p`` is intruder ``j[p]`` of aircraft ``i[p]``): the key/value projection
    then runs on those ``P`` rows only; absent slots get a ``-inf`` logit and add nothing to the pooled
    value in both layouts, so both give the same output.
    """

    def __init__(self, embed_dim: int, num_heads: int) -> None:
        super().__init__()
        if embed_dim % num_heads:
            raise ValueError(f"num_heads ({num_heads}) must divide embed_dim ({embed_dim})")
        self.num_heads = num_heads
        self.head_dim = embed_dim // num_heads
        self.q_proj = nn.Linear(embed_dim, embed_dim)
        self.kv_proj = nn.Linear(embed_dim, 2 * embed_dim)
        self.out_proj = nn.Linear(embed_dim, embed_dim)
        self.null_key = nn.Parameter(torch.zeros(embed_dim))
        self.null_value = nn.Parameter(torch.zeros(embed_dim))

    def forward(self, query: torch.Tensor, keys: torch.Tensor, mask: torch.Tensor,
                index: tuple[torch.Tensor, torch.Tensor] | None = None) -> torch.Tensor:
        M, m = mask.shape
        E = query.shape[-1]
        h, d = self.num_heads, self.head_dim
        if index is None:  # every (aircraft, slot) row; the absent ones are masked out of the softmax
            rows, slots = torch.arange(M, device=mask.device), torch.arange(m, device=mask.device)
            index = (rows.repeat_interleave(m), slots.repeat(M))
            keys = keys.reshape(M * m, E)
        i, j = index
        q = self.q_proj(query).view(M, h, d)
        k, v = self.kv_proj(keys).view(-1, 2, h, d).unbind(1)  # [P, h, d]
        # Per-head dot products as broadcast products: much faster on CPU than M tiny bmm's.
        null_logit = (q * self.null_key.view(1, h, d)).sum(-1) / math.sqrt(d)  # [M, h]
        logits = null_logit.new_full((M, m, h), float("-inf")).index_put(index, (q[i] * k).sum(-1) / math.sqrt(d))
        logits = logits.masked_fill(~mask.unsqueeze(-1), float("-inf"))  # [M, m, h]
        weights = torch.softmax(torch.cat([null_logit.unsqueeze(1), logits], dim=1), dim=1)  # [M, 1+m, h]
        pooled = (weights[:, 0].unsqueeze(-1) * self.null_value.view(1, h, d)).index_add(
            0, i, weights[:, 1:][index].unsqueeze(-1) * v)  # [M, h, d]
        return self.out_proj(pooled.reshape(M, E))


class SUASEncoder(nn.Module):
    """Common encoder of the shared actor-critic (Fig. 2): normalise, encode, attend, concatenate.

    Args:
        n_intruders: ``m``, the number of intruder rows (observation has ``1 + m`` rows).
        config: architecture hyperparameters.

    ``forward(observation, intruder_mask)``: ``observation`` float ``[*B, 1+m, 6]`` in physical
    units (Section II-A), ``intruder_mask`` bool ``[*B, 1+m]`` (row 0, the ownship, is ignored
    here). Returns ``[*B, 2 * hidden]``. Only the present intruder rows are encoded (gathered with
    ``intruder_mask.nonzero()``; a few percent of the rows in a typical airspace), so padded rows,
    even NaN/inf ones, cannot reach the output or its gradient. Where shapes must be static
    (:func:`static_shapes`: ``torch.export``, ``torch.vmap``) every row is encoded, padded rows
    replaced by zeros first (``torch.where``), with the same result.
    """

    def __init__(self, n_intruders: int, config: SUASActorCriticConfig | None = None) -> None:
        super().__init__()
        config = config or SUASActorCriticConfig()
        if not isinstance(n_intruders, int) or n_intruders < 1:
            raise ValueError(f"n_intruders must be an int >= 1, got {n_intruders!r}")
        self.n_intruders = n_intruders
        self.config = config
        args = (N_NORMALIZED_FEATURES, config.hidden, config.encoder_layers, config.negative_slope)
        self.ownship_encoder = fc_leaky_relu(*args)
        self.intruder_encoder = fc_leaky_relu(*args)  # one set of weights for every intruder row
        self.attention = MaskedAttentionPooling(config.hidden, config.heads)
        self.out_features = 2 * config.hidden

    def _check_shapes(self, observation: torch.Tensor, intruder_mask: torch.Tensor) -> None:
        rows = self.n_intruders + 1
        if observation.shape[-2:] != (rows, N_RAW_FEATURES):
            raise ValueError(
                f"observation must end with ({rows}, {N_RAW_FEATURES}), got {tuple(observation.shape)}"
            )
        if intruder_mask.shape != observation.shape[:-1]:
            raise ValueError(
                f"intruder_mask shape {tuple(intruder_mask.shape)} must equal observation shape "
                f"without its feature dim {tuple(observation.shape[:-1])}"
            )

    def forward(self, observation: torch.Tensor, intruder_mask: torch.Tensor) -> torch.Tensor:
        self._check_shapes(observation, intruder_mask)
        lead = observation.shape[:-2]
        obs = observation.reshape(-1, self.n_intruders + 1, N_RAW_FEATURES)
        present = intruder_mask.reshape(-1, self.n_intruders + 1)[:, 1:].to(torch.bool)
        scales = self.config.scales
        own = normalize_rows(obs[:, 0], scales.position, scales)
        if static_shapes():
            index, intruders = None, torch.where(present.unsqueeze(-1), obs[:, 1:], obs.new_zeros(()))
        else:
            index = present.nonzero(as_tuple=True)
            intruders = obs[:, 1:][index]  # [P, 6]
        h_own = self.ownship_encoder(own)
        h_int = self.intruder_encoder(normalize_rows(intruders, scales.relative_position, scales))
        pooled = self.attention(h_own, h_int, present, index)
        return torch.cat([h_own, pooled], dim=-1).reshape(*lead, self.out_features)
