"""Active aircraft-steps per second: ``AirspaceEnv`` at B = 256 against BlueSky 1.1.1, in one run.

Usage: ``python bench/vs_bluesky.py [--threads 1] [--batch 256] [--warmup 600] [--steps 200]``

Needs BlueSky (the ``[bluesky]`` extra: ``pip install -c constraints.txt -e ".[bluesky]"``).

- Ours: ``AirspaceEnv(ScenarioConfig(), batch_size=[B])`` under the no-control policy, stepped
  ``--warmup`` steps from empty (a flight takes about 494 s, so 600 steps fill the airspace), then
  ``--steps`` steps timed with ``env.rollout`` (as a collector steps it). Only ACTIVE aircraft count.
- BlueSky: headless (``bs.init(mode="sim", detached=True)``), ``DT 1``, ``ASAS ON`` (state-based
  conflict detection, ``ZONER`` = our 500 m detection radius, no resolution), OpenAP rotorcraft
  ``AMZN``. Its airspace is the warm state of one of our airspaces holding the rounded mean number
  of active aircraft of our warm batch (about 20), set up by ``BlueSkyAirspaceEnv`` (its settings at
  ``reset``, and ``place_aircraft`` ``CRE``ates each aircraft at its position, heading and speed with
  its remaining waypoints as its flight plan). After 10 untimed steps, ``--bluesky-steps``
  ``bs.sim.step()`` calls are timed (BlueSky alone, not our wrapper); aircraft-steps count the
  aircraft in the air at each step.

The last line is ``ratio=<ours/bluesky>`` (issue 17's target: >= 50).
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time

import torch

from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, ScenarioConfig
from torchrl_suas.envs.keys import MASK_KEY


def ours(batch: int, warmup: int, steps: int, seed: int = 0):
    """``(active aircraft-steps/s, mean active aircraft per airspace, env)`` of the timed steps."""
    env = AirspaceEnv(ScenarioConfig(horizon=warmup + steps + 10), batch_size=[batch], seed=seed)
    policy = NoControlPolicy()
    td = env.rollout(warmup, policy, break_when_any_done=False)[..., -1]["next"]
    start = time.perf_counter()
    out = env.rollout(steps, policy, break_when_any_done=False, auto_reset=False, tensordict=td)
    elapsed = time.perf_counter() - start
    active = out.get(MASK_KEY).sum().item()  # the aircraft each timed step moved
    return active / elapsed, active / (steps * batch), env


def bluesky(env: AirspaceEnv, n_aircraft: int, steps: int):
    """``(aircraft-steps/s, aircraft, airspace index)``: BlueSky flying the warm airspace of ``env``
    that holds ``n_aircraft`` aircraft (the closest count if none does)."""
    from bluesky.traffic.asas import ConflictDetection  # bs.traf.cd is a proxy of the selected method

    from torchrl_suas.envs.bluesky_env import BlueSkyAirspaceEnv

    counts = env.active.sum(1)
    b = int((counts - n_aircraft).abs().argmin())
    theirs = BlueSkyAirspaceEnv(env.config)  # its settings: DT 1, ASAS ON, RESO OFF, ZONER, ZONEDH
    theirs.reset()
    for s in env.active[b].nonzero().flatten().tolist():
        theirs.place_aircraft(0, s, int(env.route[b, s]), int(env.leg[b, s]), env.pos[b, s].tolist(),
                              float(env.psi[b, s]), float(env.speed[b, s]))
    bs = theirs.bs
    for _ in range(10):
        bs.sim.step()
    assert bs.sim.simdt == 1.0 and ConflictDetection.selected() is not ConflictDetection, "DT 1 / ASAS ON not in effect"
    assert abs(bs.traf.cd.rpz_def - env.config.detection_radius) < 0.01 and bs.traf.ntraf == int(counts[b])
    flown = 0
    start = time.perf_counter()
    for _ in range(steps):
        bs.sim.step()
        flown += bs.traf.ntraf
    elapsed = time.perf_counter() - start
    return flown / elapsed, int(counts[b]), b


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=1, help="torch threads for ours (BlueSky uses one core)")
    parser.add_argument("--batch", type=int, default=256)
    parser.add_argument("--warmup", type=int, default=600)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--bluesky-steps", type=int, default=1000)
    args = parser.parse_args(argv)
    if importlib.util.find_spec("bluesky") is None:
        print("BlueSky is not installed: pip install -c constraints.txt -e '.[bluesky]'")
        sys.exit(1)
    from importlib.metadata import version

    torch.set_num_threads(args.threads)
    rate, density, env = ours(args.batch, args.warmup, args.steps)
    print(f"ours:    AirspaceEnv B={args.batch}, torch {torch.__version__}, threads={torch.get_num_threads()}, "
          f"{density:.1f} active aircraft/airspace after {args.warmup} warm-up steps: {rate:,.0f} aircraft-steps/s")
    bs_rate, n, b = bluesky(env, round(density), args.bluesky_steps)
    print(f"bluesky: BlueSky {version('bluesky-simulator')}, DT 1, ASAS ON, {n} aircraft (airspace {b} of ours): "
          f"{bs_rate:,.0f} aircraft-steps/s")
    print(f"ratio={rate / bs_rate:.1f}")


if __name__ == "__main__":
    main()
