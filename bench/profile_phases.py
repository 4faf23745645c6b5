"""cProfile of a training phase or of the warm env, the profiles that guide the compute-floor work.

Usage: ``python bench/profile_phases.py {train,robust,env} [--iterations 3] [--steps 200] [--top 40]
[--sort cumulative]``

- ``train`` / ``robust``: ``--iterations`` iterations of the phase-1 / phase-2 recipe with the default
  config, one thread (``robust`` trains a throw-away teacher for one iteration first and runs the
  curriculum at R = 0.5, as ``bench/robust_overhead.py`` does);
- ``env``: ``--steps`` no-control steps of ``AirspaceEnv`` at B = 256, one thread, after 600 warm-up
  steps that fill the airspace (as ``bench/vs_bluesky.py`` times it).

Prints the process CPU time of the profiled part and the ``--top`` entries sorted by ``--sort``
(a ``pstats`` key: ``cumulative``, ``tottime``, ...). Profiling slows Python-heavy code more than
tensor kernels, so read the shares, not the absolute times.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import tempfile
import time
from pathlib import Path

import torch

from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, ScenarioConfig
from torchrl_suas.runs.config import parse_config
from torchrl_suas.training import RobustConfig, TrainConfig
from torchrl_suas.training.phases import train_nominal, train_robust


def profiled(fn) -> tuple[cProfile.Profile, float]:
    prof, t0 = cProfile.Profile(), time.process_time()
    prof.enable()
    fn()
    prof.disable()
    return prof, time.process_time() - t0


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=["train", "robust", "env"])
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--steps", type=int, default=200)
    parser.add_argument("--top", type=int, default=40)
    parser.add_argument("--sort", default="cumulative")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    with tempfile.TemporaryDirectory() as tmp:
        base = ["progress=false", "logger.backend=none", "threads=1"]
        if args.what == "env":
            env = AirspaceEnv(ScenarioConfig(horizon=600 + args.steps + 10), batch_size=[256], seed=0)
            policy = NoControlPolicy()
            td = env.rollout(600, policy, break_when_any_done=False)[..., -1]["next"]
            prof, cpu = profiled(lambda: env.rollout(args.steps, policy, auto_reset=False, tensordict=td,
                                                     break_when_any_done=False))
            what = f"{args.steps} warm AirspaceEnv steps at B = 256"
        else:
            limit = [f"max_iterations={args.iterations}"]
            if args.what == "train":
                cfg = parse_config(TrainConfig, base + limit + [f"run_dir={Path(tmp) / 'n'}"])
                prof, cpu = profiled(lambda: train_nominal(cfg))
            else:
                teacher = train_nominal(parse_config(TrainConfig, base + [f"run_dir={Path(tmp) / 't'}",
                                                                          "max_iterations=1"]))
                cfg = parse_config(RobustConfig, base + limit + [f"run_dir={Path(tmp) / 'r'}", "curriculum=[0.5]",
                                                                 f"teacher={teacher['checkpoint']}"])
                prof, cpu = profiled(lambda: train_robust(cfg))
            what = f"{args.iterations} iterations of the {args.what} recipe"
    out = io.StringIO()
    pstats.Stats(prof, stream=out).sort_stats(args.sort).print_stats(args.top)
    print(f"{what}: {cpu:.2f} s of CPU (profiled)\n{out.getvalue()}")


if __name__ == "__main__":
    main()
