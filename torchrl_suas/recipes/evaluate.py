"""Evaluation recipe: safety and efficiency of policies over a grid of corruption rates R (Fig. 3).

``torchrl-suas evaluate`` (the default config, the README's main job) sweeps the shipped ``nominal``
and ``robust`` policies over the paper's grid R = 0, 0.05, ..., 1 with 50 episodes per R, attacked by
the first-order adversary of the shipped nominal teacher's critic, with greedy actions: the paper's
protocol (which uses ``episodes=100``).

The protocol of the robust-RL literature is a few keys away:

- ``attacks=strongest`` (or a list of ``name@target`` entries, :mod:`torchrl_suas.evaluation.suite`)
  evaluates every policy under each attack of the suite, in the same kappa box;
- ``action_modes=[greedy,sampled]`` evaluates the mode of the policy and samples from it (sampled
  actions draw from torch's generator, seeded with the rollout's seed inside ``fork_rng``, so a
  sweep is reproducible whatever the process layout);
- ``simulator=bluesky`` lets BlueSky fly the aircraft (:class:`~torchrl_suas.envs.bluesky_env.BlueSkyAirspaceEnv`,
  the ``[bluesky]`` extra; one BlueSky per worker process, one episode per rollout), on the traffic
  that ``simulator=airspace max_batch=1`` gives our simulator (the sim-to-sim cross-check);
- policies of several training seeds (``policies=[robust,robust_seed1,...]``) are pooled per label
  (``robust``), and the statistics resample training seeds and episodes (:mod:`torchrl_suas.analysis`).
- ``resume=<run folder>`` continues a sweep that was killed or interrupted: only the rollouts
  missing from its ``episodes.partial.jsonl`` run, and the outputs are the uninterrupted sweep's
  (:mod:`torchrl_suas.evaluation.resume`).

Every (R, episode) pair of a sweep is one airspace of a batched rollout (``max_batch`` airspaces per
rollout), with R set per airspace in :class:`~torchrl_suas.transforms.GPSSpoofTransform`. A rollout's
seed is fixed by its place in the grid (``eval_seed`` + offset), so every policy, attack and action
mode meets the same traffic (common random numbers). Baselines (``no_control``, ``random``) ignore
their observation: one rollout of theirs stands for every attack and action mode. The machinery is
:mod:`torchrl_suas.evaluation.sweep` (the schema: :mod:`torchrl_suas.evaluation.config`).

Outputs in the run folder:

- ``episodes.csv`` / ``episodes.json``: one row per (policy, train_seed, R, action_mode, attack,
  episode) with every metric of :mod:`torchrl_suas.envs.metrics`;
- ``strongest.csv``: per (policy, train_seed, R, action_mode), the attack with the most NMAC events
  per episode and that attack's means;
- ``summary.csv`` / ``summary.md``: per (policy, R, action_mode, attack) and for ``attack=strongest``,
  mean / std / s.e. over episodes, IQM and means with 95% bootstrap CIs, and ``completed_fraction``
  (completed flights against the no-control baseline on the same episodes);
- ``improvement.csv``: P(policy has fewer NMAC events than ``nominal``) with its CI, per cell;
- ``fig3_safety_vs_R.png`` and a printed table.
"""

from __future__ import annotations

from torchrl_suas.evaluation.config import EvalConfig
from torchrl_suas.evaluation.sweep import run_evaluation
from torchrl_suas.runs.ray_backend import backend_session

__all__ = ["EvalConfig", "run"]


def run(cfg: EvalConfig) -> dict:
    """Sweep ``cfg.policies`` over ``cfg.corruption_probs`` x attacks x action modes and write the
    outputs above; returns ``{"run_dir", "summary", "strongest"}``. The composition (sweep tasks,
    run folder, rollouts, analysis, outputs) is :func:`torchrl_suas.evaluation.sweep.run_evaluation`.
    ``backend=ray``: Ray is connected first (a bad ``ray.address`` leaves no folder) and every
    rollout chunk is a Ray task."""
    with backend_session(cfg):
        return run_evaluation(cfg)
