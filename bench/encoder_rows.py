"""The shared encoder on the present intruder rows only, against encoding every row.

Warms up an ``AirspaceEnv`` (the default, paper scenario, ``--airspaces`` airspaces, ``--warmup`` no-control
steps), takes the active aircraft's observations, and times in process CPU time (median of
``--repeats``) one forward + input-gradient backward of a shipped policy's encoder (the attack's
inner step) two ways in one process:

- *every row*: the static-shape path (what ``torch.export`` and ``torch.vmap`` run), which encodes all
  ``m`` intruder slots and masks the absent ones out of the attention;
- *present rows*: the default path, which gathers the present intruder rows (``nonzero``) first.

It checks that both give the same embedding, reports the largest gradient difference (float32
rounding) and prints the share of intruder slots that hold an intruder. Last line:
``ratio=<every row / present rows>``.

Usage: ``python bench/encoder_rows.py [--airspaces 64] [--warmup 500] [--repeats 30] [--policy robust_tuned]``.
"""

from __future__ import annotations

import argparse
import time
from unittest import mock

import torch
from torchrl.envs.utils import step_mdp

import torchrl_suas.models.attention as attention
from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, ScenarioConfig
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.runs.config import checkpoint_path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--airspaces", type=int, default=64)
    parser.add_argument("--warmup", type=int, default=500)
    parser.add_argument("--repeats", type=int, default=30)
    parser.add_argument("--policy", default="robust_tuned")
    args = parser.parse_args()
    torch.set_num_threads(1)
    env = AirspaceEnv(ScenarioConfig(), batch_size=[args.airspaces], seed=0)
    td, policy = env.reset(), NoControlPolicy()
    with torch.no_grad():
        for _ in range(args.warmup):
            td = step_mdp(env.step(policy(td)), exclude_action=False)
    active = td["agents", "mask"]
    obs, mask = td["agents", "observation"][active], td["agents", "intruder_mask"][active]
    encoder = load_actor_critic(checkpoint_path(args.policy, "policies"), env).encoder

    def step():
        x = obs.clone().requires_grad_(True)
        emb = encoder(x, mask)
        (grad,) = torch.autograd.grad(emb.sum(), x)
        return emb.detach(), grad

    def median_cpu() -> float:
        times = []
        for _ in range(args.repeats):
            t0 = time.process_time()
            step()
            times.append(time.process_time() - t0)
        return sorted(times)[len(times) // 2]

    packed = step()
    packed_s = median_cpu()
    with mock.patch.object(attention, "static_shapes", lambda: True):
        dense = step()
        dense_s = median_cpu()
    same = torch.equal(packed[0], dense[0])
    grad_diff = float((packed[1] - dense[1]).abs().max())
    share = float(mask[:, 1:].float().mean())
    print(f"{args.policy} encoder, {obs.shape[0]} active aircraft of {args.airspaces} airspaces after {args.warmup} "
          f"steps, {share:.1%} of the {mask.shape[1] - 1} intruder slots present; one thread, median CPU ms per "
          f"forward + input-gradient backward: every row {1e3 * dense_s:.2f}, present rows {1e3 * packed_s:.2f}; "
          f"identical embedding: {same}; largest gradient difference {grad_diff:.1e} "
          f"(float32 rounding: the two backward passes sum in different orders)")
    print(f"ratio={dense_s / packed_s:.2f}")


if __name__ == "__main__":
    main()
