"""Active-aircraft steps per second of ``AirspaceEnv.rollout`` under the no-control policy.

Usage: ``python bench/env_throughput.py [--threads 2] [--steps 1000] [--batch-sizes 1 64 256 1024]``

Each batch size runs one full episode (``horizon`` steps from an empty airspace, the same rollout a
training collector sees) after a short warm-up, and counts only ACTIVE aircraft-steps (padded slots
are not counted). Target (issue 2): >= 1e6 aircraft-steps/s at B = 256 on a 2-core machine.
"""

from __future__ import annotations

import argparse
import time

import torch

from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, ScenarioConfig


def measure(batch: int, steps: int, seed: int = 0) -> tuple[float, float, float]:
    env = AirspaceEnv(ScenarioConfig(horizon=steps), batch_size=[batch], seed=seed)
    policy = NoControlPolicy()
    env.rollout(20, policy, break_when_any_done=False)  # warm-up (allocator, kernels)
    start = time.perf_counter()
    td = env.rollout(steps, policy, break_when_any_done=False)
    elapsed = time.perf_counter() - start
    active = td.get(("agents", "mask")).sum().item()
    return active / elapsed, steps / elapsed, active / (steps * batch)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, default=ScenarioConfig().horizon)
    parser.add_argument("--batch-sizes", type=int, nargs="+", default=[1, 64, 256, 1024])
    args = parser.parse_args(argv)
    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, threads={torch.get_num_threads()}, steps/episode={args.steps}")
    print(f"{'B':>6} {'aircraft-steps/s':>18} {'env-steps/s':>12} {'mean active/env':>16}")
    for batch in args.batch_sizes:
        rate, env_rate, density = measure(batch, args.steps)
        print(f"{batch:>6} {rate:>18,.0f} {env_rate:>12,.1f} {density:>16.1f}")


if __name__ == "__main__":
    main()
