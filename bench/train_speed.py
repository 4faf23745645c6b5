"""Speed (and optionally learning) of the ``train`` recipe with its default config.

Usage::

    python bench/train_speed.py [--iterations 10] [--threads 2] [--eval-episodes 0] [key=value ...]

Runs ``iterations`` PPO iterations of the ``train`` recipe (default config plus the ``key=value``
overrides; the default 10 iterations are one whole 1000-step episode of 16 airspaces, so the traffic
ramp-up at the start of each episode is represented in proportion) and prints:

- agent-transitions/s (active aircraft, over the training loop's wall-clock time),
- the wall-clock time extrapolated to the paper's 2e6 agent-transitions,
- process CPU time and the peak resident memory of the training (``resource.getrusage``, read
  before any evaluation).

With ``--eval-episodes K`` it also runs K episodes of the paper scenario (1000 steps, one airspace
each, seed ``--eval-seed``) for the no-control baseline, the initial (untrained) policy and the
trained policy (greedy and sampled), loading the trained policy with
:func:`torchrl_suas.models.loading.load_actor_critic`, and prints NMAC events per episode.
"""

from __future__ import annotations

import argparse
import resource
import tempfile
import time

import torch
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, ScenarioConfig
from torchrl_suas.runs.config import parse_config
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.training import TrainConfig, make_model, train

PAPER_BUDGET = 2_000_000


@torch.no_grad()
def evaluate(policy, episodes: int, seed: int, exploration=ExplorationType.DETERMINISTIC) -> dict:
    """NMAC events, minimum separation and completed flights per episode of the paper scenario."""
    env = AirspaceEnv(ScenarioConfig(), batch_size=[episodes], seed=seed)
    with set_exploration_type(exploration):
        td = env.rollout(env.config.horizon, policy, break_when_any_done=False)
    last = td["next", "episode"][:, -1]
    nmac = last["nmac_events"].float()
    return {"nmac": float(nmac.mean()), "nmac_std": float(nmac.std()) if episodes > 1 else 0.0,
            "min_sep": float(last["min_separation"].mean()), "flights": float(last["completed_flights"].mean())}


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--eval-episodes", type=int, default=0)
    parser.add_argument("--eval-seed", type=int, default=12345)
    parser.add_argument("--run-dir", default="")
    parser.add_argument("overrides", nargs="*", help="TrainConfig key=value overrides")
    args = parser.parse_args(argv)
    run_dir = args.run_dir or tempfile.mkdtemp(prefix="train_speed_")
    cfg = parse_config(TrainConfig, [f"run_dir={run_dir}", f"threads={args.threads}", "progress=false",
                                     "logger.backend=none", f"max_iterations={args.iterations}", *args.overrides])
    print(f"torch {torch.__version__}, threads={args.threads}, num_envs={cfg.num_envs}, "
          f"rollout_steps={cfg.rollout_steps}, frames/batch={cfg.frames_per_batch}, minibatch={cfg.minibatch_size}, "
          f"epochs={cfg.epochs}, horizon={cfg.scenario().horizon}, iterations={args.iterations}", flush=True)

    cpu0, wall0 = time.process_time(), time.perf_counter()
    summary = train(cfg)
    wall, cpu = time.perf_counter() - wall0, time.process_time() - cpu0
    rate = summary["agent_transitions"] / summary["wall_time"]
    setup = wall - summary["wall_time"]
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"agent-transitions: {summary['agent_transitions']:,} in {summary['iteration']} iterations "
          f"({summary['env_frames']:,} env frames), loop {summary['wall_time']:.1f} s + setup {setup:.1f} s, "
          f"CPU {cpu:.1f} s")
    print(f"agent-transitions/s: {rate:,.0f}")
    print(f"extrapolated wall-clock for {PAPER_BUDGET:.0e} agent-transitions: {PAPER_BUDGET / rate / 60:.1f} min")
    print(f"peak RSS: {peak_mib:,.0f} MiB")

    if args.eval_episodes:  # after the RSS measurement: evaluation rollouts keep whole episodes in memory
        base = evaluate(NoControlPolicy(), args.eval_episodes, args.eval_seed)
        torch.manual_seed(cfg.seed)  # the same initial weights as the run (prepare_run seeds, then the model)
        init = make_model(cfg, AirspaceEnv(cfg.scenario(), batch_size=[1], seed=0))
        before = evaluate(init.policy, args.eval_episodes, args.eval_seed)
        trained = load_actor_critic(summary["checkpoint"], AirspaceEnv(ScenarioConfig(), batch_size=[1]))
        after = evaluate(trained.policy, args.eval_episodes, args.eval_seed)
        sampled = evaluate(trained.policy, args.eval_episodes, args.eval_seed, ExplorationType.RANDOM)
        print(f"NMAC events per episode over {args.eval_episodes} paper-scenario episodes (R = 0):")
        for name, res in (("no-control", base), ("initial policy (greedy)", before),
                          ("trained policy (greedy)", after), ("trained policy (sampled)", sampled)):
            print(f"  {name:<26} {res['nmac']:6.2f} +- {res['nmac_std']:5.2f}   min separation "
                  f"{res['min_sep']:6.1f} m   completed flights {res['flights']:5.1f}")
        print(f"  trained greedy / no-control: {after['nmac'] / max(base['nmac'], 1e-9):.1%}")
    print(f"checkpoint: {summary['checkpoint']}")


if __name__ == "__main__":
    main()
