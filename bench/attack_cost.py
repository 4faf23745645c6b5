"""Cost of the first-order adversary (Theorem 1) against k-step PGD, and the transform's overhead.

1. Time per batch of ``first_order`` (one critic gradient, ``eq:nominal_teacher_adv_state``) and of
   ``pgd`` (k = 10 projected sign-gradient steps, the iterative inner loop the paper avoids) on a
   critic over about 10^4 aircraft observations ``[B, N, 1+m, 6]``. Target: first-order >= 8x cheaper.
2. If ``torchrl_suas.envs.AirspaceEnv`` exists: time per env step (policy + step, under ``no_grad`` as
   in a collector) with and without ``GPSSpoofTransform``. Target overhead <= 30%.

3. With ``--floor``: the transform's cost per collection step (``GPSSpoofTransform`` at R = 0.5 with
   ``adv_for_all`` as in training, on the ``("next", ...)`` tensordict of a warmed ``AirspaceEnv``)
   against its floor, one teacher-critic forward + backward on the same active aircraft's
   observations, in process CPU time; target <= 1.2.

Usage: ``python bench/attack_cost.py [--aircraft 10000] [--device cpu] [--repeats 5] [--floor]``.
This is a script, not a test; a quick run takes well under a minute on CPU. The last line is
``ratio=<pgd / first_order>``, or with ``--floor`` ``ratio=<transform / floor>``.
"""

from __future__ import annotations

import argparse
import time

import torch
from tensordict import TensorDict
from torch import nn

from torchrl_suas.transforms import AttackContext, FirstOrderAttack, PGDAttack, airspace_kappa, airspace_spoof_transform

OBS, IMASK, VALUE = ("agents", "observation"), ("agents", "intruder_mask"), ("agents", "state_value")


class MLPCritic(nn.Module):
    """Fallback critic over one [1+m, 6] observation (used if torchrl_suas.models is absent)."""

    def __init__(self, m: int, hidden: int = 64):
        super().__init__()
        self.net = nn.Sequential(nn.Linear((1 + m) * 6, hidden), nn.LeakyReLU(), nn.Linear(hidden, hidden),
                                 nn.LeakyReLU(), nn.Linear(hidden, 1))

    def forward(self, obs):
        return self.net(obs.flatten(-2) / 1000.0)


def make_critic(n: int, m: int, hidden: int, device):
    """``(critic, value_key, description)``: the paper's attention critic if available."""
    try:
        from torchrl.data import Categorical, Unbounded

        from torchrl_suas.models import make_actor_critic

        ac = make_actor_critic(Unbounded(shape=(n, 1 + m, 6)), action_spec=Categorical(3, shape=(n,)),
                               hidden=hidden, device=device)
        return ac.critic.requires_grad_(False), VALUE, f"attention critic (torchrl_suas.models, hidden={hidden})"
    except ImportError:
        return MLPCritic(m, hidden).to(device).requires_grad_(False), None, f"MLP critic (hidden={hidden})"


def synthetic_batch(b: int, n: int, m: int, device, seed: int = 0) -> TensorDict:
    g = torch.Generator().manual_seed(seed)
    scale = torch.tensor([5000.0, 5000.0, 3.14, 20.0, 8000.0, 2.57])
    obs = (torch.rand(b, n, 1 + m, 6, generator=g) * 2 - 1) * scale
    obs[..., 1:, :2] /= 10.0  # intruder rows: relative positions within ~500 m
    imask = torch.rand(b, n, 1 + m, generator=g) > 0.3
    imask[..., 0] = True
    agents = TensorDict({"observation": obs * imask[..., None], "intruder_mask": imask}, batch_size=[b, n])
    return TensorDict({"agents": agents}, batch_size=[b]).to(device)


def sync(device) -> None:
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize()


def time_call(fn, repeats: int, device) -> float:
    """Median seconds per call after one warm-up call."""
    fn()
    sync(device)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        sync(device)
        times.append(time.perf_counter() - t0)
    return sorted(times)[len(times) // 2]


def bench_attacks(args) -> None:
    n, m = args.slots, 5
    b = max(1, args.aircraft // n)
    critic, value_key, desc = make_critic(n, m, args.hidden, args.device)
    td = synthetic_batch(b, n, m, args.device)
    kappa = torch.where(td[IMASK][..., None], airspace_kappa().to(args.device), 0.0)
    ctx = AttackContext(generator=torch.Generator(device=args.device).manual_seed(0), event_dims=2,
                        critic=critic, value_key=value_key, tensordict=td, obs_key=OBS)
    obs = td[OBS]
    fo, pgd = FirstOrderAttack(), PGDAttack(steps=args.pgd_steps)
    with torch.no_grad():  # as inside a collector
        t_fo = time_call(lambda: fo(obs, kappa, ctx), args.repeats, args.device)
        t_pgd = time_call(lambda: pgd(obs, kappa, ctx), args.repeats, args.device)
    print(f"[attack cost] {desc}; batch {b} x {n} = {b * n} aircraft, obs [{b}, {n}, {1 + m}, 6], "
          f"device {args.device}, torch threads {torch.get_num_threads()}")
    print(f"  first_order: {1e3 * t_fo:8.2f} ms/batch")
    print(f"  pgd (k={args.pgd_steps}): {1e3 * t_pgd:8.2f} ms/batch")
    ratio = t_pgd / t_fo
    print(f"  ratio pgd / first_order = {ratio:.2f}x (target >= 8x: {'met' if ratio >= 8 else 'NOT met'})")
    return ratio


def bench_floor(args) -> float:
    """Median CPU seconds of the transform per collection step over its floor (see the module doc)."""
    from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, ScenarioConfig
    from torchrl_suas.models import make_actor_critic

    base = AirspaceEnv(ScenarioConfig(horizon=100_000), batch_size=[args.env_batch], device=args.device, seed=0)
    teacher = make_actor_critic(base, hidden=args.hidden, device=args.device).critic.requires_grad_(False)
    spoof = airspace_spoof_transform(teacher, corruption_prob=0.5, seed=0)
    with torch.no_grad():
        td = base.rollout(args.warmup_steps, policy=NoControlPolicy(), break_when_any_done=False)[..., -1]
    nxt = td["next"]
    mask = nxt["agents", "mask"]
    active = TensorDict({"agents": nxt["agents"][mask].select("observation", "intruder_mask")}, [int(mask.sum())])

    def transform():
        copy = nxt.clone()
        t0 = time.process_time()
        with torch.no_grad():
            spoof._call(copy)
        return time.process_time() - t0

    def floor():
        obs = active["agents", "observation"].clone().requires_grad_(True)
        t0 = time.process_time()
        value = teacher(TensorDict({"agents": {"observation": obs, "intruder_mask": active["agents", "intruder_mask"]}},
                                   active.batch_size))["agents", "state_value"]
        torch.autograd.grad(value.sum(), obs)
        return time.process_time() - t0

    times = {"transform": [], "floor": []}
    for _ in range(args.repeats * 20):
        times["transform"].append(transform())
        times["floor"].append(floor())
    med = {k: sorted(v)[len(v) // 2] for k, v in times.items()}
    print(f"[transform floor] AirspaceEnv B={args.env_batch}, {active.numel()} active aircraft, R = 0.5, "
          f"adv_for_all; median CPU ms per collection step: transform {1e3 * med['transform']:.2f}, "
          f"floor (teacher forward + backward) {1e3 * med['floor']:.2f}")
    return med["transform"] / med["floor"]


def bench_rollout(args) -> None:
    """Median time per env step (policy + step) with and without the transform, on one warmed airspace.

    The same base env is stepped alternately bare and through ``GPSSpoofTransform`` in short blocks,
    so both see the same traffic density and the same load from other processes.
    """
    try:
        from torchrl.envs import TransformedEnv

        from torchrl_suas.envs import AirspaceEnv, NoControlPolicy, ScenarioConfig
        from torchrl_suas.models import make_actor_critic
    except ImportError as err:
        print(f"[rollout overhead] skipped: {err}")
        return
    base = AirspaceEnv(ScenarioConfig(horizon=100_000), batch_size=[args.env_batch], device=args.device, seed=0)
    ac = make_actor_critic(base, hidden=args.hidden, device=args.device)
    teacher = make_actor_critic(base, hidden=args.hidden, device=args.device).critic
    with torch.no_grad():  # fill the airspace with the cheap hold policy
        td = base.rollout(args.warmup_steps, policy=NoControlPolicy(), break_when_any_done=False)[..., -1]
        td = td["next"].clone()
    active = td["agents", "mask"].float().mean().item()
    variants = {
        "plain": base,
        "uniform (bookkeeping only)": TransformedEnv(base, airspace_spoof_transform(None, corruption_prob=0.25,
                                                                                    attack="uniform", seed=0)),
        "first_order": TransformedEnv(base, airspace_spoof_transform(teacher, corruption_prob=0.25, seed=0)),
        "first_order, adv_for_all=False": TransformedEnv(
            base, airspace_spoof_transform(teacher, corruption_prob=0.25, seed=0, adv_for_all=False)),
    }
    print(f"[rollout overhead] AirspaceEnv B={args.env_batch}, N={base.n_slots} ({100 * active:.0f}% slots "
          f"active), R = 0.25, attention teacher; median ms per step (policy + env step, no_grad)")
    for policy_name, policy in (("hold policy", NoControlPolicy()), ("attention policy", ac.policy)):
        times = {name: [] for name in variants}
        with torch.no_grad():  # as in a collector
            for _ in range(args.blocks):
                for name, env in variants.items():
                    for _ in range(args.block_steps):
                        t0 = time.perf_counter()
                        _, td = env.step_and_maybe_reset(policy(td))
                        sync(args.device)
                        times[name].append(time.perf_counter() - t0)
        med = {k: sorted(v)[len(v) // 2] for k, v in times.items()}
        parts = [f"plain {1e3 * med['plain']:.2f}"]
        for name in list(variants)[1:]:
            overhead = med[name] / med["plain"] - 1.0
            target = f", target <= 30% {'met' if overhead <= 0.30 else 'NOT met'}" if name == "first_order" else ""
            parts.append(f"{name} {1e3 * med[name]:.2f} ({100 * overhead:+.0f}%{target})")
        print(f"  {policy_name}: " + "; ".join(parts))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--aircraft", type=int, default=10_000, help="aircraft observations per batch")
    p.add_argument("--slots", type=int, default=100, help="aircraft slots N per airspace in the batch")
    p.add_argument("--hidden", type=int, default=64)
    p.add_argument("--pgd-steps", type=int, default=10)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--device", default="cpu")
    p.add_argument("--env-batch", type=int, default=16)
    p.add_argument("--warmup-steps", type=int, default=600, help="steps to fill the airspace before timing")
    p.add_argument("--blocks", type=int, default=4)
    p.add_argument("--block-steps", type=int, default=10)
    p.add_argument("--threads", type=int, default=1,
                   help="torch CPU threads (default 1: on a shared machine, oversubscribed intra-op "
                        "threads make every op several times slower)")
    p.add_argument("--skip-rollout", action="store_true")
    p.add_argument("--floor", action="store_true", help="only the transform against its floor")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    if args.floor:
        print(f"ratio={bench_floor(args):.2f}")
        return
    ratio = bench_attacks(args)
    if not args.skip_rollout:
        bench_rollout(args)
    print(f"ratio={ratio:.2f}")


if __name__ == "__main__":
    main()
