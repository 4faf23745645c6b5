"""Cost of robust training (phase 2, Algorithm 1) against nominal training (phase 1), in one run.

Usage: ``python bench/robust_overhead.py [--iterations 10] [--threads 2] [key=value ...]``

Trains a throw-away teacher for one iteration, then times ``--iterations`` iterations of the
``train`` recipe and of the ``robust`` recipe (GPSSpoofTransform on the collector env, first-order
attack from the teacher critic, RobustClipPPOLoss with both KL terms, curriculum at R = 0.5 so the
corruption path is exercised) with the same default config, and prints the time per
agent-transition of each (process CPU time of the training loop, ``TrainState.cpu_time``, which
other jobs on a shared machine do not inflate; wall-clock beside it) and, last,
``ratio=<robust / nominal>``. Target: robust <= 1.3x nominal.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import torch

from torchrl_suas.recipes import robust as robust_recipe
from torchrl_suas.recipes import train as train_recipe
from torchrl_suas.runs.config import parse_config


def timed(schema, runner, overrides: list[str]) -> tuple[float, dict]:
    cfg = parse_config(schema, overrides)
    summary = runner(cfg)
    return summary["cpu_time"] / summary["agent_transitions"], summary


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--threads", type=int, default=2)
    args, overrides = parser.parse_known_args(argv)
    torch.set_num_threads(args.threads)
    base = ["progress=false", "logger.backend=none", f"threads={args.threads}", *overrides]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _, teacher = timed(train_recipe.TrainConfig, train_recipe.run, base + [f"run_dir={tmp / 'teacher'}",
                                                                               "max_iterations=1"])
        limit = [f"max_iterations={args.iterations}"]
        nominal, n_sum = timed(train_recipe.TrainConfig, train_recipe.run, base + limit + [f"run_dir={tmp / 'n'}"])
        robust, r_sum = timed(robust_recipe.RobustConfig, robust_recipe.run,
                              base + limit + [f"run_dir={tmp / 'r'}", f"teacher={teacher['checkpoint']}",
                                              "curriculum=[0.5]"])
    print(f"threads={torch.get_num_threads()}, {args.iterations} iterations each")
    for name, per, summary in (("nominal", nominal, n_sum), ("robust", robust, r_sum)):
        wall = summary["wall_time"] / summary["agent_transitions"]
        print(f"{name:8s} {1e6 * per:7.1f} us/agent-transition of CPU time, {1e6 * wall:7.1f} wall-clock "
              f"({summary['agent_transitions']} transitions)")
    print(f"ratio={robust / nominal:.2f}")


if __name__ == "__main__":
    main()
