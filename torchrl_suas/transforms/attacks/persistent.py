"""Persistent attacks that fit the airspace's row layout: :class:`DragOffAttack`, :class:`SharedSourceAttack`.

Both keep per-episode state in the attack (``stateful``), outside ``eq:r_contam``'s iid corruption:
:class:`DragOffAttack` walks a captured agent's position away (Limitation 1; a flat ``[F]`` event or
the airspace rows ``[1+m, F]``), :class:`SharedSourceAttack` shifts every aircraft within one
spoofer's radius consistently (the airspace rows only). On a row event, row 0 holds the ownship's
absolute position and rows 1..m the intruders' positions relative to it.
"""

from __future__ import annotations

from typing import Sequence

import torch

from torchrl_suas.transforms.attacks.base import Attack, AttackContext, _rand, _randn, project
from torchrl_suas.transforms.kappa import AIRSPACE_POSITION_IDX

__all__ = ["DragOffAttack", "SharedSourceAttack"]


# --------------------------------------------------------------------------- persistent attacks
def _position_index(position_idx: Sequence[int]) -> torch.Tensor:
    idx = torch.as_tensor(list(position_idx), dtype=torch.long)
    if idx.ndim != 1 or idx.numel() == 0 or (idx < 0).any() or len(set(idx.tolist())) != idx.numel():
        raise ValueError(f"position_idx: expected distinct non-negative feature indices, got {position_idx!r}")
    return idx


def _check_positive(name: str, value, allow_none: bool = False, allow_zero: bool = False):
    if value is None and allow_none:
        return None
    value = float(value)
    if not (value > 0 or (allow_zero and value == 0)) or value != value or value == float("inf"):
        raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
    return value


def _position_delta(obs: torch.Tensor, idx: torch.Tensor, own: torch.Tensor, rel: torch.Tensor | None):
    """A ``delta`` like ``obs``: ``own [*A, P]`` on row 0 (or the flat event) and ``rel [*A, m, P]`` on rows 1..m."""
    delta = torch.zeros_like(obs)
    idx = idx.to(obs.device)
    if rel is None:
        delta[..., idx] = own
    else:
        delta[..., 0, idx] = own
        delta[..., 1:, idx] = rel
    return delta


class DragOffAttack(Attack):
    """Persistent drag-off spoofing (the paper's Limitation 1), not covered by ``eq:r_contam``.

    Each step a free (not captured) active agent is captured with probability R. A captured agent's
    reported position walks away from the truth along a direction committed at capture (uniform on
    the unit sphere of the position components): at the k-th captured step (k = 1 at capture) the
    offset is ``u * min(rate * dt * k, cap)``. The agent stays captured for ``duration`` steps, then
    is released (offset back to 0) and may be captured again. The walk is smooth and self-consistent:
    nothing is resampled while captured. ``Xi`` equals ``S`` for agents not captured.

    Layout: for a flat event ``[F]`` the offset is added to features ``position_idx``. For a row
    event ``[1+m, F]`` (``AirspaceEnv``) it is added to the ownship row 0, and, with
    ``relative_rows``, subtracted from the intruder rows, which hold positions relative to the
    ownship (intruder broadcasts are unaffected: ``x_j - (x_o + offset)``).

    State (per agent slot) lives in the attack, hence in the transform; :meth:`reset_state` clears it
    per episode, :meth:`release` per slot (padded or finished aircraft).

    Args:
        rate: walk-off speed in observation units per second (default 2 m/s).
        cap: maximum walked distance (default None: the smallest kappa of the position features of
            the agent's own row, so the default walk never leaves the box). The result is projected
            onto the box in any case.
        duration: captured steps per capture (default 60).
        dt: seconds per env step (default 1, as ``AirspaceEnv``).
        position_idx: position features (default ``(0, 1)``: x, y).
        relative_rows: shift rows 1..m by ``-offset`` in a row layout (default True).
    """

    name = "drag_off"
    stateful = True

    def __init__(self, rate: float = 2.0, cap: float | None = None, duration: int = 60, dt: float = 1.0,
                 position_idx: Sequence[int] = AIRSPACE_POSITION_IDX, relative_rows: bool = True):
        super().__init__()
        self.rate = _check_positive("rate", rate)
        self.cap = _check_positive("cap", cap, allow_none=True, allow_zero=True)
        if not isinstance(duration, int) or isinstance(duration, bool) or duration < 1:
            raise ValueError(f"duration: must be an int >= 1 (steps), got {duration!r}")
        self.duration, self.dt = duration, _check_positive("dt", dt)
        self.register_buffer("position_idx", _position_index(position_idx), persistent=False)
        self.relative_rows = bool(relative_rows)
        self._remaining = self._elapsed = self._direction = None

    def _ensure_state(self, agent_shape: torch.Size, like: torch.Tensor) -> None:
        if self._remaining is not None and self._remaining.shape == agent_shape \
                and self._remaining.device == like.device:
            return
        p = self.position_idx.numel()
        self._remaining = torch.zeros(agent_shape, dtype=torch.long, device=like.device)
        self._elapsed = torch.zeros_like(self._remaining)
        self._direction = torch.zeros(*agent_shape, p, dtype=like.dtype, device=like.device)

    def _clear(self, mask: torch.Tensor) -> None:
        self._remaining = torch.where(mask, 0, self._remaining)
        self._elapsed = torch.where(mask, 0, self._elapsed)

    @property
    def captured(self) -> torch.Tensor | None:
        """bool ``[*agent_shape]``: currently captured agents (None before the first step)."""
        return None if self._elapsed is None else self._elapsed > 0

    def corruption(self, prob, obs, kappa, ctx):
        """Advance the capture process one step; returns the captured agents (flag)."""
        agent_shape = ctx.agent_shape(obs)
        self._ensure_state(agent_shape, obs)
        old = (self._remaining, self._elapsed, self._direction)
        active = ctx.active(obs)
        self._clear(~active)
        free = (self._remaining == 0) & active
        onset = free & (_rand(agent_shape, obs, ctx.generator) < prob)
        u = _randn((*agent_shape, self.position_idx.numel()), obs, ctx.generator)
        u = u / u.norm(dim=-1, keepdim=True).clamp_min(1e-12)
        self._direction = torch.where(onset[..., None], u, self._direction)
        self._remaining = torch.where(onset, self.duration, self._remaining)
        self._elapsed = torch.where(onset, 0, self._elapsed)
        captured = self._remaining > 0
        # this step is the k-th captured step: k = elapsed + 1
        self._elapsed = torch.where(captured, self._elapsed + 1, 0)
        self._remaining = torch.where(captured, self._remaining - 1, 0)
        if ctx.update_envs is not None:  # keep the state of envs whose step is discarded
            keep = ~ctx.update_envs.to(obs.device)
            keep = keep.reshape((*keep.shape, *([1] * (len(agent_shape) - keep.ndim)))).expand(agent_shape)
            self._remaining = torch.where(keep, old[0], self._remaining)
            self._elapsed = torch.where(keep, old[1], self._elapsed)
            self._direction = torch.where(keep[..., None], old[2], self._direction)
        return captured

    def offset(self, kappa: torch.Tensor, event_dims: int) -> torch.Tensor:
        """Current offset ``[*agent_shape, P]`` (0 for agents not captured)."""
        idx = self.position_idx.to(kappa.device)
        own_kappa = kappa[..., 0, :] if event_dims == 2 else kappa
        cap = own_kappa[..., idx].amin(-1) if self.cap is None else torch.full_like(own_kappa[..., 0], self.cap)
        dist = torch.minimum(self.rate * self.dt * self._elapsed.to(kappa.dtype), cap)
        return self._direction * dist[..., None]

    def forward(self, obs, kappa, ctx):
        if ctx.event_dims not in (1, 2):
            raise ValueError(f"drag_off attack: expects a flat [F] or row [1+m, F] event, got {ctx.event_dims} dims")
        agent_shape = ctx.agent_shape(obs)
        self._ensure_state(agent_shape, obs)
        kappa_full = kappa.expand(obs.shape)
        off = self.offset(kappa_full, ctx.event_dims)
        rel = None
        if ctx.event_dims == 2:
            rel = (-off if self.relative_rows else torch.zeros_like(off)).unsqueeze(-2)
            rel = rel.expand(*agent_shape, obs.shape[-2] - 1, off.shape[-1])
        return project(obs + _position_delta(obs, self.position_idx, off, rel), obs, kappa)

    def reset_state(self, env_mask=None):
        if self._remaining is None:
            return
        if env_mask is None:
            self._clear(torch.ones_like(self._remaining, dtype=torch.bool))
            return
        env_mask = env_mask.to(self._remaining.device)
        view = env_mask.reshape((*env_mask.shape, *([1] * (self._remaining.ndim - env_mask.ndim))))
        self._clear(view.expand(self._remaining.shape))

    def release(self, agent_mask):
        if self._remaining is not None:
            self._clear(agent_mask.to(self._remaining.device).expand(self._remaining.shape))

    def extra_repr(self) -> str:
        return f"rate={self.rate}, cap={self.cap}, duration={self.duration}, dt={self.dt}"


class SharedSourceAttack(Attack):
    """One spoofer per airspace whose offset corrupts every aircraft inside its radius, consistently.

    Airspace-specific (row event ``[1+m, F]``: row 0 the ownship's absolute ``x, y``, rows 1..m the
    intruders' positions relative to the ownship). With spoofer position ``p``, radius ``r`` and
    offset ``o``, an aircraft at true position ``q`` reports ``q + o * [|q - p| <= r]``. Hence for an
    ownship ``o_own = o * [own inside]`` shifts row 0, and for an intruder j the relative row shifts
    by ``o_j - o_own`` (its broadcast and the ownship's own fix are both spoofed). This is correlated
    across agents: every observer sees the same spoofed broadcast of an aircraft.

    Clip: the result is projected onto the box. With the default offset norm (the smallest position
    kappa of the ownship row) every shift satisfies ``|shift| <= kappa`` already, so the clip never
    acts and consistency is exact; a larger user ``offset`` is clipped entrywise, which then breaks
    exact consistency for those entries (``|Xi - S| <= kappa`` takes precedence).

    Corruption: the spoofer of each airspace transmits at a step with probability R (one draw per
    env, ``eq:r_contam`` at the airspace level); an agent is flagged corrupted when the spoofer
    transmits and the agent or one of its observed intruders is inside the radius. ``Xi`` is the
    observation with the spoofer transmitting.

    State per env, set at the first step of each episode: the position (``position``, or by
    default the true position of a uniformly chosen active aircraft, so the spoofer sits in the
    traffic) and the offset (``offset``, or a uniform direction times ``offset_norm``).

    Args:
        radius: spoofer radius (m, default 1000).
        position: fixed spoofer position ``[2]`` or ``[*env_shape, 2]``; None: drawn per episode.
        offset: fixed offset ``[2]`` or ``[*env_shape, 2]``; None: drawn per episode.
        offset_norm: norm of a drawn offset (default: the smallest position kappa of row 0).
        position_idx: the x, y features (default ``(0, 1)``).
    """

    name = "shared_source"
    stateful = True

    def __init__(self, radius: float = 1000.0, position=None, offset=None, offset_norm: float | None = None,
                 position_idx: Sequence[int] = AIRSPACE_POSITION_IDX):
        super().__init__()
        self.radius = _check_positive("radius", radius)
        self.register_buffer("position_idx", _position_index(position_idx), persistent=False)
        if self.position_idx.numel() != 2:
            raise ValueError("shared_source attack: position_idx must name the two features x, y")
        self.fixed_position = None if position is None else torch.as_tensor(position, dtype=torch.float32)
        self.fixed_offset = None if offset is None else torch.as_tensor(offset, dtype=torch.float32)
        for name, t in (("position", self.fixed_position), ("offset", self.fixed_offset)):
            if t is not None and (t.shape[-1:] != (2,) or not torch.isfinite(t).all()):
                raise ValueError(f"shared_source attack: {name} must be finite with last dim 2, got {t!r}")
        self.offset_norm = _check_positive("offset_norm", offset_norm, allow_none=True, allow_zero=True)
        self._pos = self._off = self._fresh = None

    # state ---------------------------------------------------------------
    def _ensure_state(self, env_shape: torch.Size, like: torch.Tensor) -> None:
        if self._fresh is not None and self._fresh.shape == env_shape and self._fresh.device == like.device:
            return
        self._pos = torch.zeros(*env_shape, 2, dtype=like.dtype, device=like.device)
        self._off = torch.zeros_like(self._pos)
        self._fresh = torch.ones(env_shape, dtype=torch.bool, device=like.device)

    def _init_fresh(self, obs: torch.Tensor, ctx: AttackContext) -> None:
        agent_shape, e = ctx.agent_shape(obs), ctx.n_env_dims(obs)
        env_shape = agent_shape[:e]
        self._ensure_state(env_shape, obs)
        if not self._fresh.any():
            return
        own = obs[..., 0, :][..., self.position_idx.to(obs.device)].reshape(*env_shape, -1, 2)
        active = ctx.active(obs).reshape(*env_shape, -1)
        if self.fixed_position is not None:
            pos = self.fixed_position.to(obs).expand(*env_shape, 2)
            placed = torch.ones(env_shape, dtype=torch.bool, device=obs.device)
        else:
            score = torch.where(active, _rand(active.shape, obs, ctx.generator), -1.0)
            pick = score.argmax(-1, keepdim=True)
            pos = own.gather(-2, pick[..., None].expand(*env_shape, 1, 2)).squeeze(-2)
            placed = active.any(-1)
        if self.fixed_offset is not None:
            off = self.fixed_offset.to(obs).expand(*env_shape, 2)
        else:
            norm = self.offset_norm
            if norm is None:
                norm = float(ctx.kappa_event[0, self.position_idx].min()) if ctx.kappa_event is not None else 0.0
            u = _randn((*env_shape, 2), obs, ctx.generator)
            off = norm * u / u.norm(dim=-1, keepdim=True).clamp_min(1e-12)
        init = self._fresh & placed
        self._pos = torch.where(init[..., None], pos, self._pos)
        self._off = torch.where(init[..., None], off, self._off)
        self._fresh = self._fresh & ~init

    def _geometry(self, obs: torch.Tensor, ctx: AttackContext):
        """``(own_inside [*A], intruder_inside [*A, m], offset [*A, 2] broadcastable)``."""
        agent_shape, e = ctx.agent_shape(obs), ctx.n_env_dims(obs)
        view = (*agent_shape[:e], *([1] * (len(agent_shape) - e)), 2)
        pos, off = self._pos.reshape(view), self._off.reshape(view)
        # a spoofer not yet placed (no active aircraft this episode) transmits nothing
        off = torch.where(self._fresh.reshape(view[:-1])[..., None], 0.0, off)
        idx = self.position_idx.to(obs.device)
        own = obs[..., 0, :][..., idx]
        intr = own.unsqueeze(-2) + obs[..., 1:, :][..., idx]
        own_in = (own - pos).norm(dim=-1) <= self.radius
        intr_in = (intr - pos.unsqueeze(-2)).norm(dim=-1) <= self.radius
        return own_in, intr_in, off

    # hooks ----------------------------------------------------------------
    def corruption(self, prob, obs, kappa, ctx):
        self._check_layout(ctx)
        self._init_fresh(obs, ctx)
        agent_shape, e = ctx.agent_shape(obs), ctx.n_env_dims(obs)
        own_in, intr_in, _ = self._geometry(obs, ctx)
        real = (kappa.expand(obs.shape)[..., 1:, :][..., self.position_idx.to(obs.device)] > 0).any(-1)
        affected = own_in | (intr_in & real).any(-1)
        transmits = _rand((*agent_shape[:e], *([1] * (len(agent_shape) - e))), obs, ctx.generator) < prob
        return transmits & affected & ctx.active(obs) & ~self._fresh.reshape(transmits.shape)

    def forward(self, obs, kappa, ctx):
        self._check_layout(ctx)
        self._init_fresh(obs, ctx)
        own_in, intr_in, off = self._geometry(obs, ctx)
        own_shift = own_in[..., None].to(obs.dtype) * off
        rel_shift = intr_in[..., None].to(obs.dtype) * off.unsqueeze(-2) - own_shift.unsqueeze(-2)
        return project(obs + _position_delta(obs, self.position_idx, own_shift, rel_shift), obs, kappa)

    def _check_layout(self, ctx: AttackContext) -> None:
        if ctx.event_dims != 2:
            raise ValueError("shared_source attack: needs the airspace row layout [1+m, F] (event_dims=2)")

    def reset_state(self, env_mask=None):
        if self._fresh is None:
            return
        if env_mask is None:
            self._fresh = torch.ones_like(self._fresh)
        else:
            self._fresh = self._fresh | env_mask.to(self._fresh.device).reshape(self._fresh.shape)

    @property
    def spoofer(self) -> tuple[torch.Tensor, torch.Tensor] | None:
        """``(position [*env_shape, 2], offset [*env_shape, 2])`` of the current episode."""
        return None if self._pos is None else (self._pos, self._off)

    def extra_repr(self) -> str:
        return f"radius={self.radius}, offset_norm={self.offset_norm}"
