"""The PPO loop of phase 1 against its compute floor, per agent-transition, in one process.

Usage: ``python bench/train_floor.py [--iterations 10] [--threads 1] [key=value ...]``

1. Runs ``--iterations`` iterations of the ``train`` recipe (the default config plus the
   ``key=value`` overrides) and keeps every collected batch (a :class:`TrainHook`).
2. Times the floor of the same work on the same batches with the same model:

   - *collect*: one forward of the collector's policy per env step, on the ``[B, N]`` observations
     of every step (what the collector has to run);
   - *update*: ``epochs`` x (forward + backward) of the actor-critic (one encoder pass feeding both
     heads) over every minibatch of ``minibatch_size`` active-aircraft rows;
   - *env*: the env's own step time, replaying the batch's actions in a fresh env with the seed of
     the run's first episode.

3. Prints both per agent-transition, the loop's wall-clock breakdown (collect / update as logged by
   :func:`~torchrl_suas.training.train`) and, last, ``ratio=<loop / floor>`` (target <= 1.5).

Both sides are measured in process CPU time (``time.process_time``), which other jobs on a shared
machine do not inflate; with ``--threads 1`` it equals the work done. Run it alone for wall-clock.
"""

from __future__ import annotations

import argparse
import tempfile
import time

import torch
from tensordict import TensorDict

from torchrl_suas.envs import AirspaceEnv
from torchrl_suas.envs.keys import (
    ACTION_KEY,
    ADV_OBS_KEY,
    AGENTS,
    CLEAN_OBS_KEY,
    CORRUPTED_KEY,
    INTRUDER_MASK_KEY,
    MASK_KEY,
    OBSERVATION_KEY,
)
from torchrl_suas.runs.config import parse_config
from torchrl_suas.training import TrainConfig, TrainHook, collector_policy, make_model, train
from torchrl_suas.training.builders import episode_seed


FLOOR_KEYS = (OBSERVATION_KEY, INTRUDER_MASK_KEY, MASK_KEY, ACTION_KEY)
#: what the phase-2 floor reads besides: S, Xi and the corruption flag (GPSSpoofTransform's keys)
PHASE2_KEYS = (CLEAN_OBS_KEY, ADV_OBS_KEY, CORRUPTED_KEY)


class KeepBatches(TrainHook):
    """Keeps a copy of ``keys`` of every collected batch (and the CPU time the copies took, which the
    loop's ``cpu_time`` includes) and the loop's logged wall-clock timings."""

    def __init__(self, keys=FLOOR_KEYS) -> None:
        self.keys = tuple(keys)
        self.batches, self.copy_s, self.collect_s, self.update_s = [], 0.0, 0.0, 0.0

    def on_batch(self, ctx, data) -> None:
        t0 = time.process_time()
        self.batches.append(data.select(*self.keys).clone())
        self.copy_s += time.process_time() - t0

    def on_iteration_end(self, ctx, metrics) -> None:
        self.collect_s += metrics["time/collect_s"]
        self.update_s += metrics["time/update_s"]


def _agents(obs: torch.Tensor, imask: torch.Tensor) -> TensorDict:
    return TensorDict({AGENTS: TensorDict({OBSERVATION_KEY[-1]: obs, INTRUDER_MASK_KEY[-1]: imask},
                                          batch_size=obs.shape[:-2])}, batch_size=obs.shape[:-3])


def floor_times(cfg: TrainConfig, batches: list, clock=time.process_time, teacher=None) -> dict[str, float]:
    """Seconds of ``clock`` of the floor's parts over ``batches`` (see the module doc).

    With a ``teacher`` (a :class:`~torchrl_suas.models.SUASActorCritic`), the floor of phase 2 on
    batches kept with :data:`PHASE2_KEYS`: two more parts, *attack* (one teacher-critic forward + input
    gradient on every step's active aircraft, the first-order attack) and *teacher* (one teacher-actor
    forward per batch, ``pi_theta_bar(.|S)`` of ``eq:anchor_kl``), and an update whose minibatches hold
    each row's observed and other observation (``eq:inv_kl`` needs the actor on both).
    """
    env = AirspaceEnv(cfg.scenario(), batch_size=[cfg.num_envs], seed=cfg.seed)
    ac = make_model(cfg, env)
    policy = collector_policy(ac)
    out = {"collect": 0.0, "update": 0.0, "env": 0.0} | ({"attack": 0.0, "teacher": 0.0} if teacher else {})
    with torch.no_grad():
        t0 = clock()
        for data in batches:
            for t in range(data.shape[1]):
                policy(_agents(data[OBSERVATION_KEY][:, t], data[INTRUDER_MASK_KEY][:, t]))
        out["collect"] = clock() - t0
    for data in batches:
        mask = data[MASK_KEY]
        obs, imask = data[OBSERVATION_KEY][mask], data[INTRUDER_MASK_KEY][mask]
        if teacher is not None:
            t0 = clock()
            for t in range(data.shape[1]):
                step = mask[:, t]
                clean = data[CLEAN_OBS_KEY][:, t][step].requires_grad_(True)
                value = teacher.critic(_agents(clean, data[INTRUDER_MASK_KEY][:, t][step]))["agents", "state_value"]
                torch.autograd.grad(value.sum(), clean)
            out["attack"] += clock() - t0
            t0 = clock()
            with torch.no_grad():
                teacher.policy(_agents(data[CLEAN_OBS_KEY][mask], imask))
            out["teacher"] += clock() - t0
            other = torch.where(data[CORRUPTED_KEY][mask][..., None], data[CLEAN_OBS_KEY][mask], data[ADV_OBS_KEY][mask])
        t0 = clock()
        for _ in range(cfg.epochs):
            perm = torch.randperm(obs.shape[0])
            for idx in perm.split(cfg.minibatch_size):
                rows_obs, rows_mask = obs[idx], imask[idx]
                if teacher is not None:
                    rows_obs, rows_mask = torch.cat([rows_obs, other[idx]]), torch.cat([rows_mask, rows_mask])
                td = ac.operator(_agents(rows_obs, rows_mask))
                (td["agents", "logits"].sum() + td["agents", "state_value"].sum()).backward()
        out["update"] += clock() - t0
    env.set_seed(episode_seed(cfg.seed, 0))
    td = env.reset()
    with torch.no_grad():
        t0 = clock()
        for data in batches:
            for t in range(data.shape[1]):
                td.set(ACTION_KEY, data[ACTION_KEY][:, t])
                td = env.step(td)["next"]
        out["env"] = clock() - t0
    return out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=10)
    parser.add_argument("--threads", type=int, default=1)
    args, overrides = parser.parse_known_args(argv)
    torch.set_num_threads(args.threads)
    keep = KeepBatches()
    with tempfile.TemporaryDirectory() as tmp:
        cfg = parse_config(TrainConfig, [f"run_dir={tmp}/run", f"threads={args.threads}", "progress=false",
                                         "logger.backend=none", f"max_iterations={args.iterations}", *overrides])
        summary = train(cfg, hooks=[keep])
    n = summary["agent_transitions"]
    floor = floor_times(cfg, keep.batches)
    us = lambda s: 1e6 * s / n  # noqa: E731
    loop = summary["cpu_time"] - keep.copy_s
    print(f"threads={args.threads}, {args.iterations} iterations, {n:,} agent-transitions, "
          f"epochs={cfg.epochs}, minibatch={cfg.minibatch_size}, num_envs={cfg.num_envs}, T={cfg.rollout_steps}")
    print(f"loop:  {us(loop):7.1f} us/agent-transition of CPU time; wall-clock {us(summary['wall_time']):.1f} "
          f"(collect {us(keep.collect_s):.1f}, update incl. GAE {us(keep.update_s):.1f})")
    print(f"floor: {us(sum(floor.values())):7.1f} us/agent-transition (policy forward {us(floor['collect']):.1f}, "
          f"forward+backward {us(floor['update']):.1f}, env step {us(floor['env']):.1f})")
    print(f"ratio={loop / sum(floor.values()):.2f}")


if __name__ == "__main__":
    main()
