"""``AirspaceEnv``: the paper's sUAS airspace (Section II, Fig. 1) as a batched TorchRL ``EnvBase``.

``B`` independent airspaces (``batch_size=[B]``) with ``N`` aircraft slots each are stepped together
as tensors; there is no Python loop over aircraft or environments.

Dynamics (``eq:single_dynamics`` / ``eq:ab_single``), per aircraft and step, in this order:

1. Speed: ``v' = clip(v + u, speed_min, speed_max)`` with ``u`` in {-2.57, 0, +2.57} m/s.
2. Position: ``x' = x + (v' cos psi + w_E) dt``, ``y' = y + (v' sin psi + w_N) dt``
   (``eq:ab_single`` with the clipped speed, i.e. ``a(s) + b(s) u`` where ``u`` is the speed change
   actually applied after clipping).
3. Waypoint switching (``h(psi)``): the aircraft flies towards its *active* waypoint. It has
   passed it once its new position lies beyond the line through the waypoint perpendicular to the
   leg (``(wp - p') . leg_dir <= 0``); the next waypoint then becomes active. Passing the last
   waypoint (the destination) terminates the aircraft and frees its slot.
4. Heading: ``psi' = chi - asin(w_cross / v')``, where ``chi`` is the bearing from ``p'`` to the
   active waypoint and ``w_cross`` the wind component across it. This is direct-to guidance with a
   wind-correction (crab) angle: the ground track points at the waypoint, so wind drift never
   accumulates and every trajectory passes within one step of each waypoint. In calm air ``psi`` is
   constant along a leg and changes only at waypoint transitions, as in the paper.
5. Along-route distance: ``d_g' = |wp - p'| + (route length remaining after wp)``. In calm air and
   away from a transition this equals ``eq:ab_single``'s ``d_g - v' dt``; with wind it is the
   exact remaining distance rather than the air-relative one.
6. ``u_-' = u``.

Traffic: per-route arrivals with inter-arrival times ``min_headway + Exp`` (mean ``1/arrival_rate``),
so the headway is at least 30 s. New aircraft start at the route origin at cruise speed in a free
slot; an arrival that finds no free slot is deferred (counted) until one frees.

Keys (``m = max_intruders``, ``"agents"`` is a nested ``Composite`` of shape ``[B, N]``):

- ``("agents", "observation")`` ``[B, N, 1+m, 6]``: row 0 ownship ``[x, y, psi, v, d_g, u_-]``, rows
  1..m the nearest intruders within d_r (nearest first), ``[x_j-x_o, y_j-y_o, psi_j, v_j, d_g_j,
  u_-_j]``; zeros where absent. Physical units: m, rad, m/s.
- ``("agents", "intruder_mask")`` ``[B, N, 1+m]`` bool: which rows are real (row 0: ownship active).
- ``("agents", "mask")`` ``[B, N]`` bool: active aircraft.
- ``("agents", "action")`` ``Categorical(3)``: 0 is -2.57, 1 hold, 2 +2.57 m/s.
- ``("agents", "reward")`` ``[B, N, 1]``: ``eq:reward`` on the true next state (plus the optional delay
  term, ``ScenarioConfig.lambda_delay``, 0 by default).
- ``("agents", "done" | "terminated" | "truncated")`` ``[B, N, 1]``; root ``done | terminated |
  truncated`` ``[B, 1]`` (truncated at the horizon; only the root resets an airspace).
- ``("episode", name)`` ``[B]``: cumulative safety metrics, see :mod:`torchrl_suas.envs.metrics`.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Categorical, Composite, Unbounded
from torchrl.envs import EnvBase

from torchrl_suas.envs.config import MAX_DETECTION_RADIUS, ScenarioConfig
from torchrl_suas.envs.keys import ACTION_KEY, AGENTS
from torchrl_suas.envs.metrics import METRIC_NAMES, SafetyMetrics
from torchrl_suas.envs.reward import reward as reward_fn

HOLD_ACTION = 1
#: Absent aircraft slots are placed this far (m) from the airspace and from each other.
GHOST_DISTANCE = 10 * MAX_DETECTION_RADIUS


def speed_command(action: torch.Tensor, acted: torch.Tensor, config: ScenarioConfig,
                  dtype: torch.dtype = torch.float32) -> torch.Tensor:
    """The speed change u (m/s) of ``Categorical(3)`` actions (0: -Delta v, 1 hold, 2: +Delta v); 0 where
    ``acted`` is False (no aircraft in the slot)."""
    return (action.to(dtype) - HOLD_ACTION) * config.speed_delta * acted


def resolve_device(device) -> torch.device:
    """``torch.device`` from a string/device, with a clear error for unknown or unavailable ones."""
    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError) as err:
        raise ValueError(f"device: unknown device {device!r} ({err})") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"device: {device!r} requested but CUDA is not available")
    if dev.type not in ("cpu", "cuda", "mps"):
        raise ValueError(f"device: unsupported device type {dev.type!r} (use 'cpu' or 'cuda')")
    return dev


def crab_heading(to_target: torch.Tensor, speed: torch.Tensor, wind: torch.Tensor) -> torch.Tensor:
    """Heading whose ground track points along ``to_target [..., 2]`` under ``wind [..., 2]``.

    ``psi = chi - asin(w_cross / v)`` with ``chi = atan2(dy, dx)`` and ``w_cross`` the wind component
    to the left of the track.
    """
    chi = torch.atan2(to_target[..., 1], to_target[..., 0])
    w_cross = -wind[..., 0] * torch.sin(chi) + wind[..., 1] * torch.cos(chi)
    return chi - torch.asin((w_cross / speed).clamp(-1.0, 1.0))


def nearest_within(pair: torch.Tensor, k: int, radius: float) -> tuple[torch.Tensor, torch.Tensor]:
    """The ``k`` smallest of each row of ``pair [B, N, N]``, ascending (``topk``), on the rows that hold
    at least one value ``<= radius`` only; the other rows get distance ``inf`` and index 0.

    Every entry ``<= radius`` is the same as the full ``topk``'s, so the intruders within the detection
    radius are unchanged; in a warm airspace about one aircraft in five has one, so this costs about a
    third of ``topk`` over every row.
    """
    near = (pair <= radius).any(-1)
    dist = torch.full((*pair.shape[:-1], k), float("inf"), dtype=pair.dtype, device=pair.device)
    idx = torch.zeros(dist.shape, dtype=torch.long, device=pair.device)
    rows = near.nonzero(as_tuple=True)
    dist[rows], idx[rows] = pair[rows].topk(k, dim=-1, largest=False, sorted=True)
    return dist, idx


class AirspaceEnv(EnvBase):
    """Batched multi-aircraft airspace of the paper (see module docstring for the exact model).

    Args:
        config: the scenario; defaults to :class:`ScenarioConfig` (the paper's constants).
        batch_size: ``[B]``, number of independent airspaces (default ``[1]``).
        device: torch device (default CPU).
        seed: seed of the env's own generator (traffic and wind); same seed, same rollout.
    """

    batch_locked = True

    def __init__(self, config: ScenarioConfig | None = None, batch_size=(1,), device="cpu", seed: int | None = None):
        config = ScenarioConfig() if config is None else config
        if not isinstance(config, ScenarioConfig):
            raise ValueError(f"config: expected a ScenarioConfig, got {type(config).__name__}")
        batch_size = torch.Size(batch_size if not isinstance(batch_size, int) else [batch_size])
        if len(batch_size) != 1 or batch_size[0] < 1:
            raise ValueError(f"batch_size: must be [B] with B >= 1, got {list(batch_size)}")
        device = resolve_device(device)
        super().__init__(device=device, batch_size=batch_size)
        self.config = config
        self.n_envs = batch_size[0]
        self.n_slots = config.n_slots
        self.routes = config.network.tensors(device)
        self._rng = torch.Generator(device=device)
        self._rng.manual_seed(torch.seed() if seed is None else seed)
        self._make_specs()
        self._alloc_state()

    # ------------------------------------------------------------------ specs
    def _make_specs(self) -> None:
        B, N, m, F = self.n_envs, self.n_slots, self.config.max_intruders, self.config.n_features
        dev = self.device
        flag = lambda *shape: Categorical(2, shape=torch.Size(shape), dtype=torch.bool, device=dev)  # noqa: E731
        self.full_observation_spec = Composite(
            agents=Composite(
                observation=Unbounded((B, N, 1 + m, F), device=dev),
                intruder_mask=flag(B, N, 1 + m),
                mask=flag(B, N),
                shape=(B, N),
            ),
            episode=Composite({name: Unbounded((B,), device=dev) for name in METRIC_NAMES}, shape=(B,)),
            shape=(B,),
        )
        self.full_action_spec = Composite(
            agents=Composite(action=Categorical(3, shape=(B, N), device=dev), shape=(B, N)),
            shape=(B,),
        )
        self.full_reward_spec = Composite(
            agents=Composite(reward=Unbounded((B, N, 1), device=dev), shape=(B, N)), shape=(B,)
        )
        self.full_done_spec = Composite(
            done=flag(B, 1), terminated=flag(B, 1), truncated=flag(B, 1),
            agents=Composite(done=flag(B, N, 1), terminated=flag(B, N, 1), truncated=flag(B, N, 1), shape=(B, N)),
            shape=(B,),
        )

    # ------------------------------------------------------------------ state
    def _alloc_state(self) -> None:
        B, N, dev = self.n_envs, self.n_slots, self.device
        f = lambda: torch.zeros(B, N, device=dev)  # noqa: E731
        i = lambda: torch.zeros(B, N, dtype=torch.long, device=dev)  # noqa: E731
        self.active = torch.zeros(B, N, dtype=torch.bool, device=dev)
        self.route, self.leg, self.flight_id = i(), i(), i()
        self.pos = torch.zeros(B, N, 2, device=dev)
        self.psi, self.speed, self.dist_to_go, self.last_command, self.spawn_time = f(), f(), f(), f(), f()
        self.time = torch.zeros(B, device=dev)
        n_routes = self.config.network.n_routes
        self.next_arrival = torch.zeros(B, n_routes, device=dev)
        self.deferred = torch.zeros(B, n_routes, dtype=torch.bool, device=dev)
        self.next_flight_id = torch.zeros(B, dtype=torch.long, device=dev)
        self.wind = torch.zeros(B, 2, device=dev)
        self.metrics = SafetyMetrics(B, N, dev)
        self._rates = torch.tensor(self.config.arrival_rates, device=dev)
        self._last_obs: TensorDict | None = None
        slots = torch.arange(1, N + 1, device=dev, dtype=torch.float32)
        self._ghost_pos = torch.stack([slots, -slots], -1) * GHOST_DISTANCE  # [N, 2], far from all and each other
        self._slot_offset = (torch.arange(B, device=dev) * N)[:, None, None]
        self._route_index = torch.arange(n_routes, device=dev)[None, :, None]

    def _draw_interarrival(self, shape) -> torch.Tensor:
        """``min_headway + Exp(mean = 1/rate - min_headway)`` per route (rate 0: never)."""
        extra_mean = (1.0 / self._rates - self.config.min_headway).clamp_min(0.0)
        e = torch.empty(shape, device=self.device).exponential_(1.0, generator=self._rng)
        return self.config.min_headway + e * extra_mean

    def _reset_envs(self, env_mask: torch.Tensor) -> None:
        cfg = self.config
        self.active &= ~env_mask[:, None]
        self.time.masked_fill_(env_mask, 0.0)
        self.next_flight_id.masked_fill_(env_mask, 0)
        self.deferred &= ~env_mask[:, None]
        # first arrival of a stationary-looking stream: Exp with mean 1/rate (memoryless start)
        first = torch.empty_like(self.next_arrival).exponential_(1.0, generator=self._rng) / self._rates
        self.next_arrival = torch.where(env_mask[:, None], first, self.next_arrival)
        wind = torch.tensor([cfg.wind_east, cfg.wind_north], device=self.device).expand(self.n_envs, 2)
        if cfg.wind_random_max > 0:
            u = torch.rand(self.n_envs, 2, device=self.device, generator=self._rng)
            ang, mag = 2 * torch.pi * u[:, 0], cfg.wind_random_max * u[:, 1]
            wind = wind + torch.stack([mag * torch.cos(ang), mag * torch.sin(ang)], -1)
        self.wind = torch.where(env_mask[:, None], wind, self.wind)
        self.metrics.reset(env_mask)

    # ------------------------------------------------------------------ traffic
    def _spawn(self, free: torch.Tensor) -> torch.Tensor:
        """Spawn due arrivals into ``free [B, N]`` slots; returns the spawned mask ``[B, N]``."""
        due = self.time[:, None] >= self.next_arrival  # [B, R]
        request_rank = torch.cumsum(due.long(), 1) - 1  # k-th request in this env takes the k-th free slot
        free_rank = torch.cumsum(free.long(), 1) - 1
        n_free = free.sum(1, keepdim=True)
        granted = due & (request_rank < n_free)  # [B, R]
        assign = granted[:, :, None] & free[:, None, :] & (free_rank[:, None, :] == request_rank[:, :, None])
        spawned = assign.any(1)  # [B, N]
        if spawned.any():
            self._init_aircraft(spawned, (assign * self._route_index).sum(1))
        newly_deferred = due & ~granted & ~self.deferred
        self.deferred = due & ~granted
        headway_floor = self.time[:, None] + self.config.min_headway
        nxt = torch.maximum(self.next_arrival + self._draw_interarrival(due.shape), headway_floor)
        self.next_arrival = torch.where(granted, nxt, self.next_arrival)
        self.metrics.record_spawns(spawned, newly_deferred)
        return spawned

    def _init_aircraft(self, spawned: torch.Tensor, route: torch.Tensor) -> None:
        rt = self.routes
        self.route = torch.where(spawned, route, self.route)
        self.leg = torch.where(spawned, torch.ones_like(self.leg), self.leg)
        origin, first_wp = rt.waypoints[self.route, 0], rt.waypoints[self.route, 1]
        self.pos = torch.where(spawned[..., None], origin, self.pos)
        cruise = torch.full_like(self.speed, self.config.cruise_speed)
        self.speed = torch.where(spawned, cruise, self.speed)
        psi0 = crab_heading(first_wp - origin, cruise, self.wind[:, None, :])
        self.psi = torch.where(spawned, psi0, self.psi)
        self.dist_to_go = torch.where(spawned, rt.length[self.route], self.dist_to_go)
        self.last_command = self.last_command.masked_fill(spawned, 0.0)
        self.spawn_time = torch.where(spawned, self.time[:, None].expand_as(self.spawn_time), self.spawn_time)
        ids = self.next_flight_id[:, None] + torch.cumsum(spawned.long(), 1) - 1
        self.flight_id = torch.where(spawned, ids, self.flight_id)
        self.next_flight_id += spawned.sum(1)
        self.active |= spawned

    # ------------------------------------------------------------------ dynamics
    def _move(self, command: torch.Tensor) -> torch.Tensor:
        """Apply ``eq:single_dynamics`` to active aircraft; returns the ``arrived`` mask ``[B, N]``."""
        cfg, rt, act = self.config, self.routes, self.active
        speed = torch.where(act, (self.speed + command).clamp(cfg.speed_min, cfg.speed_max), self.speed)
        heading = torch.stack([torch.cos(self.psi), torch.sin(self.psi)], -1)
        velocity = speed[..., None] * heading + self.wind[:, None, :]
        pos = torch.where(act[..., None], self.pos + velocity * cfg.dt, self.pos)
        n_wp = rt.n_waypoints[self.route]
        wp, leg_dir, _ = rt.lookup(self.route, self.leg)
        passed = act & (((wp - pos) * leg_dir).sum(-1) <= 0)
        leg = self.leg + passed.long()
        arrived = passed & (leg >= n_wp)
        leg = torch.minimum(leg, n_wp - 1)
        target, _, remaining = rt.lookup(self.route, leg)
        flying = act & ~arrived
        psi = torch.where(flying, crab_heading(target - pos, speed, self.wind[:, None, :]), self.psi)
        dist = (target - pos).norm(dim=-1) + remaining
        self.dist_to_go = torch.where(flying, dist, torch.where(arrived, torch.zeros_like(dist), self.dist_to_go))
        self.speed, self.pos, self.leg, self.psi = speed, pos, leg, psi
        self.last_command = torch.where(act, command, self.last_command)
        return arrived

    # ------------------------------------------------------------------ observation
    def _features(self) -> torch.Tensor:
        """Per-aircraft state rows ``[B, N, 6]`` = [x, y, psi, v, d_g, u_-] (Section II-A)."""
        return torch.cat(
            [self.pos, torch.stack([self.psi, self.speed, self.dist_to_go, self.last_command], -1)], -1
        )

    def _observe(self, present: torch.Tensor):
        """Observation of every ``present`` aircraft, from the true state.

        Returns ``(obs [B,N,1+m,6], intruder_mask [B,N,1+m], intruder_distance [B,N,m], pair_distance
        [B,N,N])``. Intruders are the ``m`` nearest present aircraft within ``d_r``, nearest first.
        ``pair_distance`` is ``inf`` on the diagonal and at least :data:`GHOST_DISTANCE` for any pair
        with an absent aircraft (absent slots sit at far-apart ghost positions: cheaper than masking).
        """
        cfg = self.config
        feats = self._features()
        pos = torch.where(present[..., None], self.pos, self._ghost_pos)
        pair = torch.cdist(pos, pos)
        pair.diagonal(dim1=1, dim2=2).fill_(float("inf"))
        dist, idx = nearest_within(pair, cfg.max_intruders, cfg.detection_radius)
        valid = dist <= cfg.detection_radius
        flat_idx = (idx + self._slot_offset).reshape(-1)  # index_select is ~4x faster than feats[b, idx]
        intruders = feats.reshape(-1, feats.shape[-1]).index_select(0, flat_idx).view(*idx.shape, -1)
        intruders[..., :2] -= feats[:, :, None, :2]  # relative positions
        intruders *= valid[..., None]
        obs = torch.cat([(feats * present[..., None])[:, :, None], intruders], 2)
        row_mask = torch.cat([present[..., None], valid], -1)
        return obs, row_mask, dist.masked_fill(~valid, float("inf")), pair

    def _output(self, obs, row_mask, reward=None, terminated=None) -> TensorDict:
        B, N = self.n_envs, self.n_slots
        truncated = (self.time >= self.config.horizon)[:, None]
        agent_term = torch.zeros(B, N, 1, dtype=torch.bool, device=self.device) if terminated is None else terminated[..., None]
        agent_trunc = truncated[:, None, :].expand(B, N, 1)
        agents = {
            "observation": obs,
            "intruder_mask": row_mask,
            "mask": row_mask[..., 0].clone(),
            "done": agent_term | agent_trunc,
            "terminated": agent_term,
            "truncated": agent_trunc.clone(),
        }
        if reward is not None:
            agents["reward"] = reward[..., None]
        return TensorDict(
            {
                AGENTS: TensorDict(agents, batch_size=(B, N)),
                "episode": self.metrics.as_tensordict((B,)),
                "done": truncated.clone(),
                "terminated": torch.zeros_like(truncated),
                "truncated": truncated,
            },
            batch_size=(B,),
            device=self.device,
        )

    # ------------------------------------------------------------------ EnvBase API
    def _step(self, tensordict: TensorDictBase) -> TensorDictBase:
        cfg = self.config
        action = tensordict.get(ACTION_KEY)
        if action.shape != (self.n_envs, self.n_slots):
            raise ValueError(f"action {ACTION_KEY}: expected shape {(self.n_envs, self.n_slots)}, got {tuple(action.shape)}")
        acted = self.active.clone()
        command = speed_command(action, acted, cfg, self.speed.dtype)
        arrived = self._move(command)
        self.time += cfg.dt
        spawned = self._spawn(free=~acted)
        present = acted | spawned
        self.active = (acted & ~arrived) | spawned
        obs, row_mask, intruder_dist, pair = self._observe(present)
        # aircraft that just arrived get their reward but leave the observation (slot freed)
        obs = obs * self.active[..., None, None]
        row_mask = row_mask & self.active[..., None]
        rew = torch.where(acted, reward_fn(intruder_dist, command, cfg, self.speed), torch.zeros_like(command))
        self.metrics.update_pairs(pair, cfg.nmac_radius, cfg.detection_radius, cfg.dt, GHOST_DISTANCE)
        flight_time = self.time[:, None] - self.spawn_time
        nominal = self.routes.length[self.route] / cfg.cruise_speed
        self.metrics.record_arrivals(arrived, flight_time, nominal)
        self.metrics.record_airborne(acted, cfg.dt)
        out = self._output(obs, row_mask, reward=rew, terminated=arrived)
        self._last_obs = out
        return out

    def _reset(self, tensordict: TensorDictBase | None = None, **kwargs) -> TensorDictBase:
        env_mask = self._env_reset_mask(tensordict)
        if env_mask.any() or self._last_obs is None:
            self._reset_envs(env_mask)
            obs, row_mask, _, _ = self._observe(self.active)
            self._last_obs = self._output(obs, row_mask)
        out = self._last_obs.exclude((AGENTS, "reward"))
        return self._clear_done(out)

    def _clear_done(self, out: TensorDict) -> TensorDict:
        out = out.clone(recurse=False)
        agents = out.get(AGENTS).clone(recurse=False)
        for key in ("done", "terminated", "truncated"):
            out.set(key, torch.zeros_like(out.get(key)))
            agents.set(key, torch.zeros_like(agents.get(key)))
        out.set(AGENTS, agents)
        return out

    def _env_reset_mask(self, tensordict: TensorDictBase | None) -> torch.Tensor:
        """Which airspaces to reset: the root ``"_reset"``; none if only agents asked; all by default."""
        if tensordict is not None:
            root = tensordict.get("_reset", None)
            if root is not None:
                return root.reshape(self.n_envs).to(self.device)
            if tensordict.get((AGENTS, "_reset"), None) is not None:
                return torch.zeros(self.n_envs, dtype=torch.bool, device=self.device)
        return torch.ones(self.n_envs, dtype=torch.bool, device=self.device)

    def _set_seed(self, seed: int | None) -> None:
        self._rng.manual_seed(torch.seed() if seed is None else int(seed))

    # ------------------------------------------------------------------ scripting
    def place_aircraft(self, env_index: int, slot: int, route: int, leg: int, xy, psi: float,
                       speed: float, last_command: float = 0.0) -> None:
        """Put one aircraft in a slot (scripted scenarios, tests): flying towards waypoint ``leg`` of
        ``route`` from position ``xy`` with heading ``psi`` (rad) and ``speed`` (m/s)."""
        n_wp = int(self.routes.n_waypoints[route])
        if not (0 <= slot < self.n_slots and 0 <= route < self.config.network.n_routes and 1 <= leg < n_wp):
            raise ValueError(f"place_aircraft: slot {slot}, route {route} or leg {leg} out of range")
        b, s = env_index, slot
        self.active[b, s] = True
        self.route[b, s], self.leg[b, s] = route, leg
        self.pos[b, s] = torch.as_tensor(xy, dtype=self.pos.dtype, device=self.device)
        self.psi[b, s], self.speed[b, s], self.last_command[b, s] = psi, speed, last_command
        wp, _, remaining = self.routes.lookup(self.route[b, s], self.leg[b, s])
        self.dist_to_go[b, s] = (wp - self.pos[b, s]).norm() + remaining
        self.spawn_time[b, s] = self.time[b]
        self.flight_id[b, s] = self.next_flight_id[b]
        self.next_flight_id[b] += 1

    # ------------------------------------------------------------------ inspection
    def snapshot(self, env_index: int = 0) -> dict:
        """Copy of one airspace's aircraft state (for rendering and export), as CPU tensors."""
        a = self.active[env_index]
        return {
            "pos": self.pos[env_index][a].cpu(),
            "psi": self.psi[env_index][a].cpu(),
            "speed": self.speed[env_index][a].cpu(),
            "flight_id": self.flight_id[env_index][a].cpu(),
            "route": self.route[env_index][a].cpu(),
            "time": float(self.time[env_index]),
        }

    def episode_metrics(self) -> TensorDict:
        """The current cumulative safety metrics, ``[B]`` per name (see :mod:`.metrics`)."""
        return self.metrics.as_tensordict((self.n_envs,))
