"""Cost of robust training (phase 2, Algorithm 1) against nominal training (phase 1), in one run.

Usage: ``python bench/robust_overhead.py [--iterations 10] [--threads 1] [key=value ...]``

Trains a throw-away teacher for one iteration, then runs ``--iterations`` iterations of the
``train`` recipe and of the ``robust`` recipe (GPSSpoofTransform on the collector env, first-order
attack from the teacher critic, RobustClipPPOLoss with both KL terms, curriculum at R = 0.5 so the
corruption path is exercised) with the same default config, and prints, per agent-transition:

- each loop's process CPU time (``TrainState.cpu_time``, which other jobs on a shared machine do
  not inflate; wall-clock beside it);
- each loop's compute floor on its own collected batches (``bench/train_floor.py``'s, plus for
  phase 2 the attack's teacher forward + input gradient per step, the teacher's logits once per
  batch and the actor on both observations of every row, which ``eq:inv_kl`` needs), and the
  floor ratio phase 2 / phase 1: what the ratio would be if both loops ran at their floors;
- last, ``ratio=<robust / nominal>`` (target <= 1.3).
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import torch
from train_floor import FLOOR_KEYS, PHASE2_KEYS, KeepBatches, floor_times

from torchrl_suas.envs import AirspaceEnv
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.runs.config import parse_config
from torchrl_suas.training import RobustConfig, TrainConfig
from torchrl_suas.training.phases import train_nominal, train_robust


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--threads", type=int, default=1)
    args, overrides = parser.parse_known_args(argv)
    torch.set_num_threads(args.threads)
    base = ["progress=false", "logger.backend=none", f"threads={args.threads}", *overrides]
    limit = [f"max_iterations={args.iterations}"]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        teacher = train_nominal(parse_config(TrainConfig, base + [f"run_dir={tmp / 'teacher'}", "max_iterations=1"]))
        runs = {}
        for name, schema, phase, keys, extra in (
                ("nominal", TrainConfig, train_nominal, FLOOR_KEYS, []),
                ("robust", RobustConfig, train_robust, FLOOR_KEYS + PHASE2_KEYS,
                 [f"teacher={teacher['checkpoint']}", "curriculum=[0.5]"])):
            cfg = parse_config(schema, base + limit + [f"run_dir={tmp / name}", *extra])
            keep = KeepBatches(keys)
            runs[name] = (cfg, keep, phase(cfg, hooks=[keep]))
        cfg_r = runs["robust"][0]
        frozen = load_actor_critic(cfg_r.teacher_path(), AirspaceEnv(cfg_r.scenario(), batch_size=[1]))
        frozen.operator.requires_grad_(False)
    print(f"threads={torch.get_num_threads()}, {args.iterations} iterations each; us per agent-transition of CPU time")
    per = {}
    for name, (cfg, keep, summary) in runs.items():
        n = summary["agent_transitions"]
        floor = floor_times(cfg, keep.batches, teacher=frozen if name == "robust" else None)
        loop = (summary["cpu_time"] - keep.copy_s) / n
        per[name] = (loop, sum(floor.values()) / n)
        parts = ", ".join(f"{k} {1e6 * v / n:.1f}" for k, v in floor.items())
        print(f"{name:8s} loop {1e6 * loop:7.1f} (wall-clock {1e6 * summary['wall_time'] / n:.1f}), "
              f"floor {1e6 * per[name][1]:7.1f} ({parts}), loop / floor {loop / per[name][1]:.2f} ({n} transitions)")
    print(f"floor ratio robust / nominal: {per['robust'][1] / per['nominal'][1]:.2f} (the ratio if both loops ran at their floors)")
    print(f"ratio={per['robust'][0] / per['nominal'][0]:.2f}")


if __name__ == "__main__":
    main()
