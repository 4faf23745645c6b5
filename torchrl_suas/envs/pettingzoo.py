"""``AirspaceParallelEnv``: the paper's airspace (Section II, Fig. 1) as a ``pettingzoo.ParallelEnv``.

The env wraps one :class:`~torchrl_suas.envs.AirspaceEnv` (``batch_size=[1]``, its ``.core``): the
dynamics (``eq:single_dynamics``), the traffic, the reward (``eq:reward``) and the safety metrics are
the core's, computed by the same tensors; this module only translates slots to PettingZoo agents.

Agents
    One agent per *flight* (the occupancy of one aircraft slot from spawn to arrival), named
    ``uas_<k>`` with ``k`` the flight's rank of arrival in the episode (the core's ``flight_id``; flights
    spawning on the same step are ranked by slot; the Fig. 4 frame labels them ``UAS<k>``). An agent
    appears on the step its aircraft spawns, in all five dicts of that step, and leaves when it
    arrives (``terminated``) or at the horizon (``truncated``); it never comes back, and a slot reused
    by a later flight is a new agent.

The agent bound (``possible_agents``)
    ``n_routes * ceil(horizon / max(min_headway, dt))``, i.e. routes x ceil(horizon / min_headway)
    whenever the headway is at least one step (the paper's 30 s vs dt = 1 s). On one route, two spawns are at least
    ``min_headway`` apart (the core draws ``min_headway + Exp`` and floors a deferred arrival's
    successor at ``spawn time + min_headway``) and at least one step apart (one spawn per route per
    step). The exposed spawns fall at times in ``[dt, horizon)``, an interval shorter than
    ``horizon``, so a route holds at most ``ceil(horizon / spacing)`` of them. The bound does not
    depend on the random arrivals, so the agent list is fixed before any episode, as PettingZoo and
    TorchRL's wrapper require (the paper's scenario: 2 * ceil(1000 / 30) = 68 agents).

API choices
    - Empty airspace. PettingZoo ends an episode when ``env.agents`` is empty, but the airspace is
      empty at the start (the first arrival comes after the first step) and between traffic waves.
      ``reset`` and ``step`` therefore step the core on through empty steps (nothing acts, nothing is
      rewarded, no metric changes) until an aircraft is present or the horizon is reached: one
      PettingZoo step may span several core steps, and ``env.agents`` is empty only when the
      episode is over. The core's RNG draws are the same, so a seed gives the same episode as
      ``AirspaceEnv`` (same traffic, same ``episode_metrics()``).
    - A flight spawning on the horizon step never acts: it is not an agent (the metrics count it, as
      in ``AirspaceEnv``).
    - ``reset`` returns observations and infos for *all* ``possible_agents`` (zeros for flights not
      yet spawned), which ``torchrl.envs.PettingZooWrapper`` needs to build its specs and reset
      data; ``step`` returns the live agents only.
    - ``step`` ignores actions for agents that are not live (the wrapper sends one for every agent
      of its group); a live agent without an action holds its speed.
    - ``infos[agent]`` holds the aircraft's safety events of the step (:data:`INFO_KEYS`): NMAC and
      loss-of-separation encounters it entered (counted once per pair and encounter, as
      ``episode/nmac_events``: summed over agents and steps they give twice the episode's count)
      and whether another aircraft is within ``d_pz`` / ``d_r`` now.
    - The terminal observation of an arriving aircraft is zeros with an all-False mask (its slot is
      freed), as in ``AirspaceEnv``.

TorchRL round trip
    ``PettingZooWrapper(env, use_mask=True, done_on_any=False, categorical_actions=True)`` works; by
    default it groups the agents as ``"uas"`` and nests the Dict observation, giving
    ``("uas", "observation", "observation")``. :func:`to_torchrl` instead groups every agent as
    ``"agents"`` and lifts the Dict's entries (:class:`AirspaceObservationKeys`) so the package's keys
    (:mod:`torchrl_suas.envs.keys`) apply: the shipped policies and ``airspace_spoof_transform`` run
    on it unchanged (``tests/test_pettingzoo.py`` checks the NMAC events against ``AirspaceEnv``).
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium
import numpy as np
import torch
from pettingzoo import ParallelEnv
from tensordict import TensorDict, TensorDictBase
from torchrl.data import Categorical, Composite
from torchrl.envs import PettingZooWrapper, TransformedEnv
from torchrl.envs.transforms import Transform

from torchrl_suas.envs.airspace import HOLD_ACTION, AirspaceEnv
from torchrl_suas.envs.config import ScenarioConfig
from torchrl_suas.envs.keys import (
    ACTION_KEY,
    AGENTS,
    INTRUDER_MASK_KEY,
    OBS_KEY,
    REWARD_KEY,
    TERMINATED_KEY,
)

__all__ = ["AirspaceParallelEnv", "AirspaceObservationKeys", "INFO_KEYS", "max_flights", "to_torchrl"]

#: Entries of one agent's Dict observation (the leaf names of the package keys).
OBS_NAME, MASK_NAME = OBS_KEY[-1], INTRUDER_MASK_KEY[-1]
#: Per-aircraft safety events in ``infos[agent]``, ints: NMAC / loss-of-separation encounters entered
#: this step (one per partner), and whether another aircraft is within ``d_pz`` / ``d_r`` now.
INFO_KEYS = ("nmac_events", "los_events", "in_nmac", "in_los")
N_ACTIONS = 3


def max_flights(config: ScenarioConfig) -> int:
    """The agent bound ``n_routes * ceil(horizon / max(min_headway, dt))`` (module docstring)."""
    spacing = max(config.min_headway, config.dt)
    return config.network.n_routes * math.ceil(config.horizon / spacing)


class AirspaceParallelEnv(ParallelEnv):
    """PettingZoo Parallel API over :class:`~torchrl_suas.envs.AirspaceEnv` (module docstring).

    Args:
        config: the scenario (default: the paper's, :class:`~torchrl_suas.envs.ScenarioConfig`).
        seed: seed of the core's generator (traffic and wind); ``reset(seed=s)`` re-seeds it.
        render_mode: ``None`` or ``"rgb_array"`` (the Fig. 4 traffic snapshot as an ``[H, W, 3]`` uint8).
        device: torch device of the core.

    Observations: ``{"observation": Box((1+m, 6), float32), "intruder_mask": MultiBinary(1+m)}``,
    physical units as in ``AirspaceEnv`` (row 0 ownship ``[x, y, psi, v, d_g, u_-]``, rows 1..m the
    nearest intruders within ``d_r``, relative positions). Actions: ``Discrete(3)``, 0 is -2.57 m/s,
    1 hold, 2 +2.57 m/s (Section II-A).
    """

    metadata = {"name": "suas_airspace_v0", "render_modes": ["rgb_array"], "is_parallelizable": True}

    def __init__(self, config: ScenarioConfig | None = None, *, seed: int | None = None,
                 render_mode: str | None = None, device="cpu"):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode: expected None or 'rgb_array', got {render_mode!r}")
        self.core = AirspaceEnv(config, batch_size=[1], device=device, seed=seed)
        self.config = self.core.config
        self.render_mode = render_mode
        self.possible_agents = [f"uas_{k}" for k in range(max_flights(self.config))]
        rows = 1 + self.config.max_intruders
        # one space object per agent, built once: observation_space(a) is observation_space(a)
        self.observation_spaces = {
            a: gymnasium.spaces.Dict({
                OBS_NAME: gymnasium.spaces.Box(-np.inf, np.inf, (rows, self.config.n_features), np.float32),
                MASK_NAME: gymnasium.spaces.MultiBinary(rows),
            }) for a in self.possible_agents
        }
        self.action_spaces = {a: gymnasium.spaces.Discrete(N_ACTIONS) for a in self.possible_agents}
        self.agents: list[str] = []
        self._slot_agent: dict[int, str] = {}  # slot -> live agent
        self._agent_slot: dict[str, int] = {}  # live agent -> slot
        self._started = False

    # ------------------------------------------------------------------ spaces
    def observation_space(self, agent: str) -> gymnasium.spaces.Dict:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> gymnasium.spaces.Discrete:
        return self.action_spaces[agent]

    # ------------------------------------------------------------------ core stepping
    def _read(self, td: TensorDictBase, prev_nmac=None, prev_los=None) -> dict[str, np.ndarray]:
        """One core output as numpy arrays of the single airspace: per-slot observation, mask,
        reward, arrival flag and the per-aircraft safety events (``INFO_KEYS``)."""
        metrics = self.core.metrics
        nmac, los = metrics.in_nmac[0], metrics.in_los[0]
        out = {
            "obs": td.get(OBS_KEY)[0].cpu().numpy(),
            "mask": td.get(INTRUDER_MASK_KEY)[0].cpu().numpy().astype(np.int8),
            "truncated": bool(td.get("truncated").reshape(-1)[0]),
            "active": self.core.active[0].cpu().numpy(),
            "flight": self.core.flight_id[0].cpu().numpy(),
            "in_nmac": nmac.any(-1).long().cpu().numpy(),
            "in_los": los.any(-1).long().cpu().numpy(),
        }
        reward = td.get(REWARD_KEY, None)
        n = self.core.n_slots
        out["reward"] = np.zeros(n, np.float32) if reward is None else reward[0, :, 0].cpu().numpy()
        out["arrived"] = td.get(TERMINATED_KEY)[0, :, 0].cpu().numpy()
        # encounters entered this step: pairs in NMAC / LoS now that were not on the previous step
        for name, now, prev in (("nmac_events", nmac, prev_nmac), ("los_events", los, prev_los)):
            new = now if prev is None else now & ~prev
            out[name] = new.sum(-1).cpu().numpy()
        return out

    def _core_step(self, command: torch.Tensor) -> dict[str, np.ndarray]:
        """Step the core with the per-slot action indices ``command [1, N]``."""
        prev_nmac, prev_los = self.core.metrics.in_nmac[0].clone(), self.core.metrics.in_los[0].clone()
        td = TensorDict({ACTION_KEY: command}, batch_size=[1], device=self.core.device)
        return self._read(self.core.step(td).get("next"), prev_nmac, prev_los)

    def _hold(self) -> torch.Tensor:
        return torch.full((1, self.core.n_slots), HOLD_ACTION, dtype=torch.long, device=self.core.device)

    def _skip_empty(self, out: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Step the core on while its airspace is empty and the horizon not reached."""
        while not out["active"].any() and not out["truncated"]:
            out = self._core_step(self._hold())
        return out

    def _spawned(self, out: dict[str, np.ndarray]) -> list[tuple[int, str]]:
        """``(slot, agent)`` of the flights that spawned on the core step ``out``, in arrival order."""
        if out["truncated"]:
            return []  # a flight spawning on the horizon step never acts: not an agent
        new = [(int(out["flight"][s]), int(s)) for s in np.flatnonzero(out["active"]) if int(s) not in self._slot_agent]
        born = []
        for flight, slot in sorted(new):
            if flight >= len(self.possible_agents):  # cannot happen under the bound (module docstring)
                raise RuntimeError(f"flight {flight} exceeds the agent bound {len(self.possible_agents)}")
            born.append((slot, self.possible_agents[flight]))
        return born

    @staticmethod
    def _obs(out: dict[str, np.ndarray], slot: int) -> dict[str, np.ndarray]:
        return {OBS_NAME: out["obs"][slot].copy(), MASK_NAME: out["mask"][slot].copy()}

    @staticmethod
    def _info(out: dict[str, np.ndarray], slot: int) -> dict[str, int]:
        return {k: int(out[k][slot]) for k in INFO_KEYS}

    def _placeholder(self, agent: str) -> dict[str, np.ndarray]:
        space = self.observation_spaces[agent]
        return {OBS_NAME: np.zeros(space[OBS_NAME].shape, np.float32),
                MASK_NAME: np.zeros(space[MASK_NAME].shape, np.int8)}

    # ------------------------------------------------------------------ Parallel API
    def reset(self, seed: int | None = None, options: dict[str, Any] | None = None):
        """New episode (``options`` is accepted and unused). Returns ``(observations, infos)`` for
        every possible agent: the live ones, then zero placeholders for flights not yet spawned."""
        if seed is not None:
            self.core.set_seed(int(seed), static_seed=True)
        out = self._read(self.core.reset())
        out = self._skip_empty(out)
        self._slot_agent, self._agent_slot = {}, {}
        born = self._spawned(out)
        for slot, agent in born:
            self._slot_agent[slot], self._agent_slot[agent] = agent, slot
        self.agents = [agent for _, agent in born]
        self._started = True
        observations = {a: self._obs(out, s) for s, a in born}
        infos = {a: self._info(out, s) for s, a in born}
        zero_info = dict.fromkeys(INFO_KEYS, 0)
        for agent in self.possible_agents:
            observations.setdefault(agent, self._placeholder(agent))
            infos.setdefault(agent, dict(zero_info))
        return observations, infos

    def step(self, actions: dict[str, Any]):
        """One decision step of every live agent (module docstring: it may span empty core steps)."""
        if not self._started:
            raise RuntimeError("AirspaceParallelEnv.step: call reset() first")
        if not self.agents:
            raise RuntimeError("AirspaceParallelEnv.step: the episode is over (no live agents); call reset()")
        command = self._hold()
        for agent, action in actions.items():
            slot = self._agent_slot.get(agent)
            if slot is None:
                continue  # not live (a placeholder, a finished flight): ignored
            a = int(action)
            if not 0 <= a < N_ACTIONS:
                raise ValueError(f"action of {agent}: expected an index in [0, {N_ACTIONS}), got {action!r}")
            command[0, slot] = a
        out = self._core_step(command)
        obs, rew, term, trunc, info = {}, {}, {}, {}, {}
        # the agents that acted: their next observation, reward and events; arrivals leave
        for agent in self.agents:
            slot = self._agent_slot[agent]
            obs[agent], info[agent] = self._obs(out, slot), self._info(out, slot)
            rew[agent] = float(out["reward"][slot])
            term[agent], trunc[agent] = bool(out["arrived"][slot]), out["truncated"]
            if term[agent] or trunc[agent]:
                del self._slot_agent[slot], self._agent_slot[agent]
        # nobody left and no new flight: step through the empty airspace
        if not out["active"].any():
            out = self._skip_empty(out)
        # flights that spawned on the (last) core step join, in all five dicts
        for slot, agent in self._spawned(out):
            self._slot_agent[slot], self._agent_slot[agent] = agent, slot
            obs[agent], info[agent] = self._obs(out, slot), self._info(out, slot)
            rew[agent], term[agent], trunc[agent] = 0.0, False, False
        self.agents = sorted(self._agent_slot, key=lambda a: int(a.rsplit("_", 1)[1]))
        return obs, rew, term, trunc, info

    def episode_metrics(self) -> dict[str, float]:
        """The episode's cumulative safety metrics (:mod:`.metrics`), as ``AirspaceEnv.episode_metrics()``."""
        return {name: float(value[0]) for name, value in self.core.episode_metrics().items()}

    def render(self) -> np.ndarray | None:
        """The Fig. 4 traffic snapshot as an ``[H, W, 3]`` uint8 array (``render_mode="rgb_array"``)."""
        if self.render_mode is None:
            gymnasium.logger.warn("AirspaceParallelEnv.render() without render_mode: pass render_mode='rgb_array'")
            return None
        import matplotlib.pyplot as plt

        from torchrl_suas.envs.render import render_airspace

        fig = render_airspace(self.core, 0)
        try:
            fig.canvas.draw()
            return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        finally:
            plt.close(fig)

    def close(self) -> None:
        pass


class AirspaceObservationKeys(Transform):
    """Lift ``PettingZooWrapper``'s nested Dict observation to the package keys.

    ``(AGENTS, "observation")`` holds the Dict ``{"observation", "intruder_mask"}`` after the wrapper;
    this transform makes it the tensor ``OBS_KEY`` and writes ``INTRUDER_MASK_KEY`` as bool, the
    layout of ``AirspaceEnv`` that the models and ``airspace_spoof_transform`` read. The wrapper's
    ``("agents", "mask")`` is already :data:`~torchrl_suas.envs.keys.MASK_KEY`.
    """

    def __init__(self):
        super().__init__(in_keys=[], out_keys=[])

    def _lift(self, td: TensorDictBase) -> TensorDictBase:
        nested = td.get(OBS_KEY, None)
        if isinstance(nested, TensorDictBase):
            group = td.get(AGENTS)
            group.del_(OBS_NAME)
            group.set(OBS_NAME, nested.get(OBS_NAME))
            group.set(MASK_NAME, nested.get(MASK_NAME).bool())
        return td

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._lift(next_tensordict)

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._lift(tensordict_reset)

    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        group = observation_spec[AGENTS]
        nested = group[OBS_NAME]
        if isinstance(nested, Composite):
            mask = nested[MASK_NAME]
            del group[OBS_NAME]
            group[OBS_NAME] = nested[OBS_NAME].clone()
            group[MASK_NAME] = Categorical(2, shape=mask.shape, dtype=torch.bool, device=mask.device)
        return observation_spec


def to_torchrl(env: AirspaceParallelEnv, **kwargs) -> TransformedEnv:
    """``env`` as a TorchRL env with the package's keys: ``PettingZooWrapper(env, group_map={"agents":
    env.possible_agents}, use_mask=True, done_on_any=False, categorical_actions=True)`` plus
    :class:`AirspaceObservationKeys`. ``kwargs`` go to the wrapper (e.g. ``device=``)."""
    wrapper = PettingZooWrapper(env, group_map={AGENTS: list(env.possible_agents)}, use_mask=True,
                                done_on_any=False, categorical_actions=True, **kwargs)
    return TransformedEnv(wrapper, AirspaceObservationKeys())
