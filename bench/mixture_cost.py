"""Cost of the mixed training adversary (``attack=mixed``) with and without ``attack_mix_compact``.

The adversary of the mix stage draws, per aircraft and step, one entry of the ``strongest`` suite
(:class:`~torchrl_suas.transforms.MixedAttack`). Without compacting every entry runs on every
aircraft, so a step costs the *sum* of the four attacks; compacted, each entry runs only on the
aircraft that drew it, so a step costs at best about their *mean* (the part of each attack's cost
that does not scale with the batch stays).

On a warmed ``AirspaceEnv`` (the ``("next", ...)`` tensordicts of ``--snapshots`` consecutive steps),
``GPSSpoofTransform`` at R = 0.5 with ``adv_for_all`` (as in training) is timed in process CPU time
for: the full mixture, the compact mixture, and each entry alone. The teacher is the shipped
``nominal_tuned`` and the learner the shipped ``robust_warm_d005_mix_tuned`` (the networks the mix
stage attacks). The variants run in turn on the same snapshots, so other load on the machine
affects them alike.

Usage: ``python bench/mixture_cost.py [--env-batch 16] [--repeats 10] [--threads 1]``.
This is a script, not a test (about a minute on one CPU core). The last line is
``ratio=<compact / full>``.
"""

from __future__ import annotations

import argparse
import time

import torch

from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, ScenarioConfig
from torchrl_suas.evaluation import SUITES, parse_suite
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.pretrained import shipped_path
from torchrl_suas.training.builders import training_attack
from torchrl_suas.transforms import airspace_spoof_transform


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--env-batch", type=int, default=16, help="airspaces (the recipes' num_envs)")
    p.add_argument("--warmup-steps", type=int, default=600, help="steps to fill the airspace before timing")
    p.add_argument("--snapshots", type=int, default=10, help="consecutive steps timed")
    p.add_argument("--repeats", type=int, default=10)
    p.add_argument("--threads", type=int, default=1)
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)

    base = AirspaceEnv(ScenarioConfig(horizon=100_000), batch_size=[args.env_batch], seed=0)
    teacher = load_actor_critic(shipped_path("nominal_tuned"), base)
    learner = load_actor_critic(shipped_path("robust_warm_d005_mix_tuned"), base)
    specs = parse_suite(list(SUITES["strongest"]))
    variants = {"full": training_attack(specs, teacher, learner, compact=False),
                "compact": training_attack(specs, teacher, learner, compact=True)}
    variants.update({spec.label: training_attack([spec], teacher, learner) for spec in specs})
    spoofs = {name: airspace_spoof_transform(teacher.critic, corruption_prob=0.5, attack=attack, seed=0)
              for name, attack in variants.items()}
    with torch.no_grad():
        rollout = base.rollout(args.warmup_steps + args.snapshots, policy=NoControlPolicy(),
                               break_when_any_done=False)
    snapshots = [rollout[:, t]["next"] for t in range(args.warmup_steps, args.warmup_steps + args.snapshots)]
    active = sum(int(s["agents", "mask"].sum()) for s in snapshots) / len(snapshots)

    times = {name: [] for name in spoofs}
    with torch.no_grad():  # as inside a collector
        for _ in range(args.repeats):
            for name, spoof in spoofs.items():
                for snap in snapshots:
                    copy = snap.clone()
                    t0 = time.process_time()
                    spoof._call(copy)
                    times[name].append(time.process_time() - t0)
    med = {name: sorted(v)[len(v) // 2] for name, v in times.items()}
    entries = [med[spec.label] for spec in specs]
    mean, total = sum(entries) / len(entries), sum(entries)
    print(f"[mixture cost] AirspaceEnv B={args.env_batch}, {active:.0f} active aircraft per step, R = 0.5, "
          f"adv_for_all; median CPU ms per collection step, torch threads {torch.get_num_threads()}")
    for spec, t in zip(specs, entries):
        print(f"  {spec.label:<26} {1e3 * t:8.2f}")
    print(f"  {'sum of the entries':<26} {1e3 * total:8.2f}")
    print(f"  {'mean of the entries':<26} {1e3 * mean:8.2f}")
    print(f"  {'mixture, full':<26} {1e3 * med['full']:8.2f}  ({med['full'] / total:.2f} of the sum)")
    print(f"  {'mixture, compact':<26} {1e3 * med['compact']:8.2f}  ({med['compact'] / mean:.2f} of the mean)")
    print(f"ratio={med['compact'] / med['full']:.2f}")


if __name__ == "__main__":
    main()
