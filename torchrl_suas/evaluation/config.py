"""The schema of an evaluation sweep (:class:`EvalConfig`) and the protocol's constants.

:class:`EvalConfig` is validated when built: every policy and the teacher must resolve to a loadable
checkpoint (a file, a run folder or a shipped name, :func:`~torchrl_suas.runs.config.checkpoint_path`)
and act in the configured airspace, so a bad value is a :class:`~torchrl_suas.runs.config.ConfigError`
naming its key before any work starts.
"""

from __future__ import annotations

import importlib.util
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from torchrl_suas.evaluation.resume import check_resume
from torchrl_suas.evaluation.suite import AttackSpec, legacy_entry, parse_suite
from torchrl_suas.io.checkpoint import load_checkpoint
from torchrl_suas.pretrained import info, policy_path, shipped_path
from torchrl_suas.runs.config import (ConfigError, RayConfig, RecipeConfig, check, check_backend, check_loadable,
                                      checkpoint_path)
from torchrl_suas.runs.stages import file_digest

__all__ = ["ACTION_MODES", "ATTACK_TARGETS", "BASELINES", "EPISODE_COLUMNS", "PAPER_GRID", "SIMULATORS",
           "STRONGEST_COLUMNS", "SUITE_EPISODES", "SUITE_GRID", "EvalConfig", "provenance"]

BASELINES = ("no_control", "random")
ATTACK_TARGETS = ("teacher", "policy_critic", "policy_actor")  # attack_target (the single-attack keys)
ACTION_MODES = ("greedy", "sampled")
#: Who flies the aircraft: our ``AirspaceEnv`` or BlueSky (``BlueSkyAirspaceEnv``, the ``[bluesky]`` extra).
SIMULATORS = ("airspace", "bluesky")
PAPER_GRID = [round(0.05 * i, 2) for i in range(21)]  # Sec. IV-B: R = 0, 0.05, ..., 1
#: The grid and episodes per R of ``reproduce suite=strongest`` (the R values the robustness criteria
#: name): one training seed's five policies under the four attacks of ``attacks=strongest`` and both
#: action modes, measured at 576-702 s on the 2-core reference machine with two workers.
SUITE_GRID = [0.0, 0.15, 0.35, 0.5, 0.95]
SUITE_EPISODES = 16
#: The leading columns of ``episodes.csv`` (every other metric of the env follows).
EPISODE_COLUMNS = ("policy", "train_seed", "R", "action_mode", "attack", "episode", "nmac_events", "min_separation",
                   "nmac_time", "completed_flights", "mean_delay")
STRONGEST_COLUMNS = ("policy", "train_seed", "R", "action_mode", "strongest_attack", "nmac_events", "min_separation",
                     "mean_delay", "completed_flights", "episodes")


@dataclass
class EvalConfig(RecipeConfig):
    policies: list = field(default_factory=lambda: ["nominal", "robust"])  # shipped names, baselines, files or run folders
    policy: str = ""  # shorthand for policies=[<policy>], e.g. policy=robust
    labels: list = field(default_factory=list)  # display names (default: the policy strings, shipped _seed<k> cut)
    episodes: int = 50  # per R; the paper's protocol is 100
    corruption_probs: list = field(default_factory=lambda: list(PAPER_GRID))
    attacks: Any = field(default_factory=list)  # a suite name (strongest) or [name@target, ...]; empty: attack@attack_target
    attack: str = "first_order"
    attack_target: str = "teacher"  # whose gradient: teacher (paper) | policy_critic | policy_actor
    teacher: str = "nominal"  # checkpoint (or shipped name) whose critic drives the teacher attacks
    adversaries: list = field(default_factory=list)  # pa_ad@adversary: each policy's director ('' for a baseline)
    action_modes: list = field(default_factory=list)  # greedy | sampled; empty: [greedy], or [sampled] with greedy=false
    greedy: bool = True
    max_batch: int = 1050
    eval_seed: int = 20_000
    bootstrap_reps: int = 2000  # replicates of every bootstrap CI
    plot: bool = True
    workers: int = 0  # processes running the batched rollouts in parallel; 0: up to the CPU count
    simulator: str = "airspace"  # airspace | bluesky: BlueSky flies the aircraft, one episode per rollout (max_batch=1)
    backend: str = "local"  # local: worker processes (workers); ray: every rollout chunk a Ray task (ray.*)
    ray: RayConfig = field(default_factory=RayConfig)
    resume: str = ""  # the run folder of an interrupted sweep: the same command continues it there

    def __post_init__(self):
        super().__post_init__()
        if self.policy:
            self.policies = [self.policy]
        check(len(self.policies) > 0, "policies", "a non-empty list", self.policies)
        check(self.episodes >= 1, "episodes", ">= 1", self.episodes)
        check(len(self.corruption_probs) > 0 and all(_is_prob(r) for r in self.corruption_probs)
              and len({float(r) for r in self.corruption_probs}) == len(self.corruption_probs),
              "corruption_probs", "a non-empty list of distinct values in [0, 1]", self.corruption_probs)
        check(self.attack_target in ATTACK_TARGETS, "attack_target", f"one of {ATTACK_TARGETS}", self.attack_target)
        check(self.max_batch >= 1, "max_batch", ">= 1", self.max_batch)
        check(self.workers >= 0, "workers", ">= 0 (0: automatic)", self.workers)
        check_backend(self.backend)
        check(self.simulator in SIMULATORS, "simulator", f"one of {SIMULATORS}", self.simulator)
        if self.simulator == "bluesky":
            if importlib.util.find_spec("bluesky") is None:
                raise ConfigError("simulator: bluesky needs BlueSky, which is not installed here "
                                  "(pip install -c constraints.txt -e '.[bluesky]')")
            check(self.device == "cpu", "device", "cpu with simulator=bluesky (BlueSky runs on the CPU)", self.device)
        check(self.bootstrap_reps >= 100, "bootstrap_reps", ">= 100", self.bootstrap_reps)
        check(not self.labels or len(self.labels) == len(self.policies), "labels",
              f"empty or one label per policy ({len(self.policies)})", self.labels)
        for p in self.policies:
            check(p in BASELINES or policy_path(str(p)) is not None, "policies",
                  f"baseline names {BASELINES}, shipped policy names, existing checkpoint files or run folders", p)
        check(not self.teacher or policy_path(self.teacher) is not None, "teacher",
              "empty, a shipped policy name, an existing checkpoint file or a run folder", self.teacher)
        legacy = (self.attack, self.attack_target) != ("first_order", "teacher")
        check(not (self.attacks and legacy), "attacks", "given without attack/attack_target (use one or the other)",
              self.attacks)
        entries = self.attacks if self.attacks else [legacy_entry(self.attack, self.attack_target)]
        if not isinstance(entries, str):
            entries = [str(e) for e in entries]
        try:
            self.attacks = [spec.label for spec in parse_suite(entries)]
        except ValueError as err:
            raise ConfigError(f"{'attacks' if self.attacks else 'attack'}: {err}") from None
        self.action_modes = [str(m) for m in self.action_modes] or ["greedy" if self.greedy else "sampled"]
        check(all(m in ACTION_MODES for m in self.action_modes) and len(set(self.action_modes)) == len(self.action_modes),
              "action_modes", f"distinct values of {ACTION_MODES}", self.action_modes)
        uses_teacher = any(s.target == "teacher" for s in self.suite())
        check(not (uses_teacher and any(float(r) > 0 for r in self.corruption_probs)) or bool(self.teacher), "teacher",
              "set (e.g. teacher=nominal) for the teacher attacks at R > 0", self.teacher)
        for p in self.policies:
            if p not in BASELINES:
                check_loadable(checkpoint_path(str(p), "policies"), self.scenario(), "policies")
        if self.teacher and uses_teacher:
            check_loadable(checkpoint_path(self.teacher, "teacher"), self.scenario(), "teacher")
        self._check_adversaries()
        cells = self.policy_cells()
        duplicate = next((c for c in cells if cells.count(c) > 1), None)
        check(duplicate is None, "policies", "distinct (label, training seed) pairs: a duplicate would count one "
              f"training run twice; {duplicate} appears twice", self.policies)
        if self.resume:
            self.run_dir = check_resume(self)

    def _check_adversaries(self) -> None:
        """Each trained policy under ``pa_ad@adversary`` needs a director trained against it (its
        ``victim`` is the same checkpoint file, by path or by content)."""
        learned = any(spec.learned for spec in self.suite())
        check(not self.adversaries or len(self.adversaries) == len(self.policies), "adversaries",
              f"empty or one per policy ({len(self.policies)})", self.adversaries)
        check(learned or not self.adversaries, "adversaries", "empty without a pa_ad@adversary entry in attacks",
              self.adversaries)
        if not learned:
            return
        for policy, adversary in zip(self.policies, self.adversaries or [""] * len(self.policies)):
            if policy in BASELINES:
                continue
            check(bool(adversary), "adversaries", f"a learned adversary (adversary recipe run) for {policy!r}",
                  self.adversaries)
            path = checkpoint_path(str(adversary), "adversaries", shipped=False)
            check_loadable(path, self.scenario(), "adversaries")
            victim = (load_checkpoint(path)["state"].get("config") or {}).get("victim", "")
            found = policy_path(str(victim)) if victim else None
            target = checkpoint_path(str(policy), "policies")
            same = found is not None and (Path(found).resolve() == Path(target).resolve()
                                          or file_digest(found) == file_digest(target))
            check(same, "adversaries", f"a director trained against {policy!r} (its victim: {victim!r})", str(adversary))

    def adversary_of(self, name: str) -> Path | None:
        """The checkpoint of policy ``name``'s learned adversary (None without one)."""
        if not self.adversaries:
            return None
        spec = dict(zip(map(str, self.policies), map(str, self.adversaries))).get(str(name), "")
        return checkpoint_path(spec, "adversaries", shipped=False) if spec else None

    def policy_cells(self) -> list[tuple[str, int | None]]:
        """``(label, training seed)`` of every policy."""
        labels = self.labels or [None] * len(self.policies)
        found = [provenance(str(p)) for p in self.policies]
        return [(str(label or default), seed) for (default, seed), label in zip(found, labels)]

    def cells(self) -> list[tuple[str, str]]:
        """The (action mode, attack) cells of every trained policy; a baseline's single rollout
        stands for all of them (it ignores its observation), so only its first cell is run."""
        return [(m, a) for m in self.action_modes for a in self.attacks]

    def task_cells(self, name: str, mode: str, attack: str) -> list[tuple[str, str]]:
        """The (action mode, attack) cells whose rows one rollout of policy ``name`` gives: its own,
        or every cell for a baseline."""
        return self.cells() if name in BASELINES else [(mode, attack)]

    def suite(self) -> list[AttackSpec]:
        return parse_suite(self.attacks)


def _is_prob(value) -> bool:
    try:
        return 0.0 <= float(value) <= 1.0
    except (TypeError, ValueError):
        return False


def provenance(name: str) -> tuple[str, int | None]:
    """``(default label, training seed)`` of a policy string: a shipped ``<variant>_seed<k>`` is
    labelled ``<variant>``; the seed is the one its training config records (None for baselines)."""
    if name in BASELINES:
        return name, None
    path = checkpoint_path(name, "policies")
    shipped = path.stem
    if shipped_path(shipped) is not None and Path(path).resolve() == shipped_path(shipped):
        seed = int(info(shipped)["config"]["seed"])
        return (re.sub(rf"_seed{seed}$", "", name) if shipped == name else name), seed
    config = load_checkpoint(path)["state"].get("config") or {}
    return name, int(config["seed"]) if "seed" in config else None
