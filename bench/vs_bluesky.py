"""Active aircraft-steps per second: ``AirspaceEnv`` at B = 256 against BlueSky 1.1.1, in one run.

Usage: ``python bench/vs_bluesky.py [--threads 1] [--batch 256] [--warmup 600] [--steps 200]``

Needs BlueSky (the ``[bluesky]`` extra: ``pip install -c constraints.txt -e ".[bluesky]"``).

- Ours: ``AirspaceEnv(ScenarioConfig(), batch_size=[B])`` under the no-control policy, stepped
  ``--warmup`` steps from empty (a flight takes about 494 s, so 600 steps fill the airspace), then
  ``--steps`` steps timed with ``env.rollout`` (as a collector steps it). Only ACTIVE aircraft count.
- BlueSky: headless (``bs.init(mode="sim", detached=True)``), ``DT 1``, ``ASAS ON`` (state-based
  conflict detection, ``ZONER`` = our 500 m detection radius, no resolution), OpenAP rotorcraft
  ``AMZN``. Its airspace is the warm state of one of our airspaces holding the rounded mean number
  of active aircraft of our warm batch (about 20): each aircraft ``CRE``ated at its position, heading
  and speed with its remaining waypoints as its flight plan. After 10 untimed steps, ``--steps``
  ``bs.sim.step()`` calls are timed; aircraft-steps count the aircraft in the air at each step.

The last line is ``ratio=<ours/bluesky>`` (issue 17's target: >= 50).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import io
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
    from torchrl_suas.envs.bluesky import AIRCRAFT_TYPE, FT, KT, NM, ZONE_DH_FT, compass_heading, tas_to_cas
    from torchrl_suas.envs.bluesky_env import start_bluesky

    counts = env.active.sum(1)
    b = int((counts - n_aircraft).abs().argmin())
    bs = start_bluesky()  # its working folder: envs.bluesky_env.default_workdir()
    cfg = env.config
    with contextlib.redirect_stdout(io.StringIO()):  # its navdata reload messages
        bs.sim.reset()
    for cmd in ["DT 1", "ASAS ON", "RESO OFF", f"ZONER {cfg.detection_radius / NM:.9f}", f"ZONEDH {ZONE_DH_FT:g}"]:
        bs.stack.stack(cmd)
    to_ll = lambda xy: cfg.network.to_latlon(torch.as_tensor(xy, dtype=torch.float64)).tolist()  # noqa: E731
    for s in env.active[b].nonzero().flatten().tolist():
        lat, lon = to_ll(env.pos[b, s].tolist())
        acid = f"UAS{int(env.flight_id[b, s]):04d}"
        cas = tas_to_cas(float(env.speed[b, s]), cfg.altitude_ft * FT) / KT
        bs.stack.stack(f"CRE {acid} {AIRCRAFT_TYPE} {lat:.9f} {lon:.9f} {compass_heading(float(env.psi[b, s])):.6f} "
                       f"{cfg.altitude_ft:g} {cas:.6f}")
        for wp in cfg.network.routes[int(env.route[b, s])].waypoints[int(env.leg[b, s]):]:
            wlat, wlon = to_ll(wp)
            bs.stack.stack(f"ADDWPT {acid} {wlat:.9f} {wlon:.9f}")
    bs.sim.op()
    for _ in range(10):
        bs.sim.step()
    from bluesky.traffic.asas import ConflictDetection  # bs.traf.cd is a proxy of the selected method

    assert bs.sim.simdt == 1.0 and ConflictDetection.selected() is not ConflictDetection, "DT 1 / ASAS ON not in effect"
    assert abs(bs.traf.cd.rpz_def - cfg.detection_radius) < 0.01 and bs.traf.ntraf == int(counts[b])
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
