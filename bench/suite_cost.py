"""Cost of the strongest-attack suite per (policy, R, action mode, attack) unit.

Runs one shipped policy over the suite's default grid (``SUITE_GRID``, ``--episodes`` episodes per
R, default ``SUITE_EPISODES``, the paper scenario) as one batched rollout per attack of ``attacks=strongest``, exactly as
``torchrl-suas evaluate`` does, in this process with one thread. Prints, per attack, the seconds of
that rollout and per unit (one R of it), then the projection for one training seed's five policies
with both action modes on ``--workers`` processes. Last line: ``ratio=<projected minutes / 40>``
(the suite's budget is 40 min per training seed; sampled actions cost what greedy ones do).

Usage: ``python bench/suite_cost.py [--episodes 16] [--policy robust] [--workers 2]``.
"""

from __future__ import annotations

import argparse
import time

import torch

from torchrl_suas.evaluation.suite import SUITES
from torchrl_suas.runs.config import parse_config
from torchrl_suas.evaluation.config import SUITE_EPISODES, SUITE_GRID, EvalConfig
from torchrl_suas.evaluation.sweep import evaluate_chunk, rollout_chunks


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=SUITE_EPISODES)
    parser.add_argument("--policy", default="robust")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--policies", type=int, default=5, help="policies per training seed")
    args = parser.parse_args()
    torch.set_num_threads(1)
    grid = ",".join(str(r) for r in SUITE_GRID)
    cfg = parse_config(EvalConfig, [f"policy={args.policy}", "attacks=strongest", f"episodes={args.episodes}",
                                    f"corruption_probs=[{grid}]", "progress=false"])
    (start, chunk), = rollout_chunks(cfg)
    total = 0.0
    print(f"{args.policy}: {len(SUITE_GRID)} R x {args.episodes} episodes in one rollout per attack (1 thread)")
    for attack in SUITES["strongest"]:
        t0 = time.perf_counter()
        evaluate_chunk(cfg, args.policy, args.policy, 0, "greedy", attack, start, chunk, torch.device("cpu"))
        wall = time.perf_counter() - t0
        total += wall
        print(f"  {attack:<28} {wall:7.1f} s per rollout, {wall / len(SUITE_GRID):6.1f} s per unit")
    projected = total * args.policies * 2 / args.workers / 60
    print(f"one training seed: {args.policies} policies x 2 action modes x {len(SUITES['strongest'])} attacks x "
          f"{len(SUITE_GRID)} R = {args.policies * 2 * len(SUITES['strongest']) * len(SUITE_GRID)} units, "
          f"projected {projected:.1f} min on {args.workers} workers")
    print(f"ratio={projected / 40:.2f}")


if __name__ == "__main__":
    main()
