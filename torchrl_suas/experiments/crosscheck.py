"""The sim-to-sim cross-check of ``AirspaceEnv`` against BlueSky (``BlueSkyAirspaceEnv``), issue 17.

No control (:func:`no_control_crosscheck`): episode ``e`` is ``AirspaceEnv(config, batch_size=[1],
seed=seed0 + e)`` and ``BlueSkyAirspaceEnv(config, seed=seed0 + e)`` stepped with the hold action;
both draw the same traffic (same generator, same seed): the same flights, each identified by its
route and spawn time (flight ids can differ: simultaneous spawns take free slots in slot order,
and slots free when flights arrive). Per flight, the position difference at every step both simulators have it in the air
(:func:`compare_flights`); per episode, NMAC events, minimum separation, completed flights and LOS
events from each env's metrics (our code on each simulator's positions) and BlueSky's own LOS count.

Closed loop (:func:`closed_loop_table`): the rows of ``evaluate simulator=airspace max_batch=1`` and
``evaluate simulator=bluesky`` (same seeds, one episode per rollout, so the same traffic), paired
by (policy, R, episode): each simulator's mean with its 95% bootstrap CI and the paired difference
(BlueSky minus ours) with its CI.

``tools/bluesky_crosscheck.py`` runs both and writes ``docs/results/bluesky-crosscheck/`` and the
tables of ``docs/bluesky-crosscheck.md``.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.envs.utils import step_mdp

from torchrl_suas.analysis.stats import interval_estimates
from torchrl_suas.envs import AirspaceEnv, ScenarioConfig
from torchrl_suas.envs.airspace import HOLD_ACTION
from torchrl_suas.envs.keys import ACTION_KEY, TERMINATED_KEY

__all__ = ["HYSTERESIS_M", "TARGETS", "EpisodeTrace", "closed_loop_table", "compare_episodes", "compare_flights",
           "encounters", "no_control_crosscheck", "no_control_summary", "trace_episode"]

#: Exit hysteresis (m) of the flicker-free NMAC recount (:func:`encounters`).
HYSTERESIS_M = 5.0
#: The issue's targets for the no-control comparison.
TARGETS = {"position_m": 25.0, "nmac_identical": 0.90, "min_separation_m": 5.0, "completed_identical": 1.0}


@dataclass
class EpisodeTrace:
    """One episode of one env: final metrics and, per flight ``(route, spawn time s)``, its track
    ``{step: (x, y)}`` (from the step it first moves to the step it arrives) and arrival step."""

    metrics: dict[str, float]
    tracks: dict[tuple[int, float], dict[int, tuple[float, float]]] = field(default_factory=dict)
    arrivals: dict[tuple[int, float], int] = field(default_factory=dict)
    bluesky_los_events: int | None = None
    nmac_radius: float = 100.0


def trace_episode(env: AirspaceEnv, steps: int | None = None,
                  policy: Callable[[TensorDictBase], TensorDictBase] | None = None) -> EpisodeTrace:
    """Reset ``env`` (one airspace) and step it ``steps`` times (default: the horizon) with ``policy``
    (default: the hold action), recording every flight's position after each step."""
    if env.n_envs != 1:
        raise ValueError(f"trace_episode: expected one airspace, got batch_size={list(env.batch_size)}")
    steps = env.config.horizon if steps is None else steps
    trace = EpisodeTrace(metrics={}, nmac_radius=env.config.nmac_radius)
    hold = torch.full((1, env.n_slots), HOLD_ACTION, dtype=torch.long)
    with torch.no_grad():
        td = env.reset()
        for t in range(1, steps + 1):
            moving = env.active[0].clone()  # the aircraft this step moves (not those it spawns)
            if policy is None:
                td.set(ACTION_KEY, hold)
            else:
                td = policy(td)
            td = env.step(td)
            arrived = td.get(("next", *TERMINATED_KEY))[0, :, 0]
            for slot in moving.nonzero().flatten().tolist():
                fid = (int(env.route[0, slot]), float(env.spawn_time[0, slot]))
                trace.tracks.setdefault(fid, {})[t] = tuple(env.pos[0, slot].tolist())
                if bool(arrived[slot]):
                    trace.arrivals[fid] = t
            metrics = td.get(("next", "episode"))
            td = step_mdp(td, exclude_action=False)
    trace.metrics = {k: float(metrics.get(k)[0]) for k in metrics.keys()}
    trace.bluesky_los_events = getattr(env, "bluesky_los_events", None)
    return trace


def encounters(trace: EpisodeTrace, radius: float, hysteresis: float = 0.0) -> int:
    """NMAC events of ``trace`` recounted from its tracks: a pair enters at distance ``<= radius`` and
    leaves only beyond ``radius + hysteresis``. With 0 this is ``episode/nmac_events`` up to the
    rounding of distances (the env's are float32, these float64, from the same positions); a few
    metres keep a pair that trails at the radius itself (a distance that rounds to either side of
    it) from counting as many entries."""
    flights = sorted(trace.tracks)
    steps = sorted({t for track in trace.tracks.values() for t in track})
    if len(flights) < 2 or not steps:
        return 0
    col = {t: i for i, t in enumerate(steps)}
    xy = np.full((len(steps), len(flights), 2), np.nan)
    for k, fid in enumerate(flights):
        for t, p in trace.tracks[fid].items():
            xy[col[t], k] = p
    d = np.linalg.norm(xy[:, :, None, :] - xy[:, None, :, :], axis=-1)  # [T, F, F], NaN where absent
    iu = np.triu_indices(len(flights), 1)
    d = d[:, iu[0], iu[1]]  # [T, pairs]
    inside = np.zeros(d.shape[1], dtype=bool)
    count = 0
    with np.errstate(invalid="ignore"):
        for row in d:
            enter = ~inside & (row <= radius)
            count += int(enter.sum())
            inside = (inside | enter) & (row <= radius + hysteresis)  # NaN (a flight gone) leaves
    return count


def compare_flights(ours: EpisodeTrace, theirs: EpisodeTrace) -> list[dict]:
    """Per flight of ``ours``: the position difference (m) to the same flight of ``theirs`` at every
    step both have it (``mean``, ``median``, ``max``), and both arrival steps (None: still flying)."""
    rows = []
    for fid, track in sorted(ours.tracks.items()):
        other = theirs.tracks.get(fid, {})
        common = sorted(set(track) & set(other))
        d = [math.dist(track[t], other[t]) for t in common]
        rows.append({"route": fid[0], "spawn_time": fid[1], "steps": len(common),
                     "steps_ours": len(track), "steps_bluesky": len(other),
                     "mean_diff_m": statistics.fmean(d) if d else math.nan,
                     "median_diff_m": statistics.median(d) if d else math.nan,
                     "max_diff_m": max(d) if d else math.nan,
                     "arrival_ours": ours.arrivals.get(fid), "arrival_bluesky": theirs.arrivals.get(fid)})
    return rows


def compare_episodes(ours: EpisodeTrace, theirs: EpisodeTrace) -> dict:
    """The per-episode quantities of the issue's table, from each env's metrics."""
    out = {}
    for name in ("nmac_events", "min_separation", "completed_flights", "los_events", "nmac_time", "mean_delay",
                 "spawned", "deferrals"):
        out[f"{name}_ours"], out[f"{name}_bluesky"] = ours.metrics[name], theirs.metrics[name]
    out["los_events_bluesky_cd"] = theirs.bluesky_los_events
    radius = ours.nmac_radius
    for tag, trace in (("ours", ours), ("bluesky", theirs)):
        out[f"nmac_tracks_{tag}"] = encounters(trace, radius)
        out[f"nmac_hyst{HYSTERESIS_M:g}_{tag}"] = encounters(trace, radius, HYSTERESIS_M)
    return out


def no_control_crosscheck(config: ScenarioConfig, seeds: list[int], bluesky_kwargs: dict | None = None,
                          keep: Callable[[int], bool] = lambda seed: False, progress: Callable[[str], None] = print):
    """The no-control comparison over ``seeds`` (one episode each). Returns ``(flight rows, episode
    rows, {seed: (ours, theirs)} for the seeds where ``keep(seed)``)``."""
    from torchrl_suas.envs.bluesky_env import BlueSkyAirspaceEnv  # BlueSky (GPL-3.0) only here

    flights, episodes, kept = [], [], {}
    for seed in seeds:
        ours = trace_episode(AirspaceEnv(config, batch_size=[1], seed=seed))
        theirs = trace_episode(BlueSkyAirspaceEnv(config, seed=seed, **(bluesky_kwargs or {})))
        flights += [{"seed": seed, **row} for row in compare_flights(ours, theirs)]
        episodes.append({"seed": seed, **compare_episodes(ours, theirs)})
        if keep(seed):
            kept[seed] = (ours, theirs)
        e = episodes[-1]
        progress(f"seed {seed}: NMAC {e['nmac_events_ours']:g}/{e['nmac_events_bluesky']:g}, min sep "
                 f"{e['min_separation_ours']:.1f}/{e['min_separation_bluesky']:.1f} m, completed "
                 f"{e['completed_flights_ours']:g}/{e['completed_flights_bluesky']:g}")
    return flights, episodes, kept


def no_control_summary(flights: list[dict], episodes: list[dict]) -> list[dict]:
    """The issue's no-control table: one row per quantity with its measure, target and verdict."""
    per_max = [f["max_diff_m"] for f in flights if f["steps"] > 0]
    per_mean = [f["mean_diff_m"] for f in flights if f["steps"] > 0]
    n = len(episodes)
    same_nmac = sum(e["nmac_events_ours"] == e["nmac_events_bluesky"] for e in episodes) / n
    sep = [abs(e["min_separation_ours"] - e["min_separation_bluesky"]) for e in episodes]
    same_done = sum(e["completed_flights_ours"] == e["completed_flights_bluesky"] for e in episodes) / n
    arrive = [f["arrival_bluesky"] - f["arrival_ours"] for f in flights
              if f["arrival_ours"] is not None and f["arrival_bluesky"] is not None]
    t = TARGETS
    return [
        {"quantity": f"position difference per flight ({len(per_max)} flights): median over flights of the "
                     "flight's max", "value": statistics.median(per_max), "max": max(per_max),
         "target": f"<= {t['position_m']:g} m median", "met": statistics.median(per_max) <= t["position_m"]},
        {"quantity": "position difference per flight: median over flights of the flight's mean",
         "value": statistics.median(per_mean), "max": max(per_mean), "target": f"<= {t['position_m']:g} m median",
         "met": statistics.median(per_mean) <= t["position_m"]},
        {"quantity": f"per-episode NMAC events identical ({n} episodes)", "value": same_nmac,
         "max": max(abs(e["nmac_events_ours"] - e["nmac_events_bluesky"]) for e in episodes),
         "target": f">= {t['nmac_identical']:.0%} of episodes", "met": same_nmac >= t["nmac_identical"]},
        {"quantity": "per-episode NMAC events identical, recounted from the tracks in float64",
         "value": sum(e["nmac_tracks_ours"] == e["nmac_tracks_bluesky"] for e in episodes) / n,
         "max": max(abs(e["nmac_tracks_ours"] - e["nmac_tracks_bluesky"]) for e in episodes),
         "target": "(diagnostic)", "met": None},
        {"quantity": f"per-episode NMAC events identical, recounted with a {HYSTERESIS_M:g} m exit hysteresis",
         "value": sum(e[f"nmac_hyst{HYSTERESIS_M:g}_ours"] == e[f"nmac_hyst{HYSTERESIS_M:g}_bluesky"]
                      for e in episodes) / n,
         "max": max(abs(e[f"nmac_hyst{HYSTERESIS_M:g}_ours"] - e[f"nmac_hyst{HYSTERESIS_M:g}_bluesky"])
                    for e in episodes),
         "target": "(diagnostic)", "met": None},
        {"quantity": "minimum separation per episode: abs. difference, median", "value": statistics.median(sep),
         "max": max(sep), "target": f"<= {t['min_separation_m']:g} m median",
         "met": statistics.median(sep) <= t["min_separation_m"]},
        {"quantity": "completed flights identical (fraction of episodes)", "value": same_done,
         "max": max(abs(e["completed_flights_ours"] - e["completed_flights_bluesky"]) for e in episodes),
         "target": "identical", "met": same_done >= t["completed_identical"]},
        {"quantity": "arrival time, BlueSky minus ours (s): mean over flights", "value": statistics.fmean(arrive)
         if arrive else math.nan, "max": max(map(abs, arrive)) if arrive else math.nan, "target": "(reported)",
         "met": None},
    ]


def _cell_rows(rows: list[dict]) -> dict[tuple, dict[int, dict]]:
    out: dict[tuple, dict[int, dict]] = {}
    for r in rows:
        out.setdefault((r["policy"], float(r["R"]), r["action_mode"], r["attack"]), {})[int(r["episode"])] = r
    return out


def closed_loop_table(ours: list[dict], theirs: list[dict], metrics=("nmac_events", "min_separation", "mean_delay"),
                      reps: int = 2000) -> list[dict]:
    """Per (policy, R, action mode, attack) cell found in both: for every metric, each simulator's
    mean with its 95% bootstrap CI over episodes and the paired per-episode difference (BlueSky
    minus ours) with its CI. Episodes where a metric is NaN (no flight completed) are skipped."""
    a, b = _cell_rows(ours), _cell_rows(theirs)
    table = []
    for cell in sorted(set(a) & set(b)):
        episodes = sorted(set(a[cell]) & set(b[cell]))
        row = {"policy": cell[0], "R": cell[1], "action_mode": cell[2], "attack": cell[3], "episodes": len(episodes)}
        for m in metrics:
            x = np.array([float(a[cell][e][m]) for e in episodes])
            y = np.array([float(b[cell][e][m]) for e in episodes])
            for tag, values in (("ours", x), ("bluesky", y), ("diff", y - x)):
                values = np.where(np.isfinite(values), values, np.nan)
                if np.isnan(values).all():
                    est = {"mean": math.nan, "mean_lo": math.nan, "mean_hi": math.nan}
                else:
                    est = interval_estimates(values[None, :], reps=reps, iqm=False)
                row[f"{m}_{tag}"], row[f"{m}_{tag}_lo"], row[f"{m}_{tag}_hi"] = est["mean"], est["mean_lo"], est["mean_hi"]
        table.append(row)
    return table
