"""The schemas of the training recipes: :class:`TrainConfig` (phase 1), :class:`RobustConfig` (phase 2)
and :class:`AdversaryConfig` (the learned adversary of a trained policy).

Defaults are the paper's (Section IV-A); fields marked *ours* are choices the paper does not make.
Every value is validated when the config is built, so a bad one is a
:class:`~torchrl_suas.runs.config.ConfigError` naming its key before any work starts.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path

import torch

from torchrl_suas.evaluation.suite import TARGETS, AttackSpec, parse_suite
from torchrl_suas.models import SUASActorCriticConfig
from torchrl_suas.runs.config import ConfigError, RecipeConfig, check, check_backend, check_loadable, checkpoint_path
from torchrl_suas.training.schedules import SCHEDULES
from torchrl_suas.transforms.attacks import ATTACKS, MixedAttack
from torchrl_suas.transforms.kappa import airspace_kappa
from torchrl_suas.transforms.victim import VICTIM_MODES

__all__ = ["TrainConfig", "RobustConfig", "AdversaryConfig", "CollectorConfig", "PAPER_CURRICULUM", "CURRICULUM_MODES",
           "ATTACK_TARGETS", "MIXED"]

#: The R values of the paper's phase-2 curriculum (Algorithm 1, line 7).
PAPER_CURRICULUM = (0.0, 0.05, 0.15, 0.25, 0.35, 0.5)
CURRICULUM_MODES = ("staged", "sampled")
#: Whose network the phase-2 adversary differentiates (:mod:`torchrl_suas.training.adversary`).
ATTACK_TARGETS = ("teacher", "policy_critic", "policy_actor")
#: ``attack`` of a mixed-strategy adversary over the entries of ``attack_mix``.
MIXED = MixedAttack.name


@dataclass
class CollectorConfig:
    """Where the training data is collected (the learner always stays in this process).

    backend: ``local`` (a ``Collector`` here, or ``collector_workers`` ``MultiSyncCollector``
        processes) or ``ray``: ``num_collectors`` Ray actors, TorchRL's ``Collector(backend="ray")``
        (:mod:`torchrl_suas.training.ray_collector`), each with its own env of
        ``num_envs / num_collectors`` airspaces. With no Ray instance running, a local one is started
        for the run (set ``RAY_ADDRESS`` to use a cluster).
    num_collectors: Ray collector actors (``backend=ray`` only).
    num_cpus: CPUs Ray reserves for each collector actor.
    """

    backend: str = "local"
    num_collectors: int = 1
    num_cpus: float = 1.0

    def __post_init__(self):
        check_backend(self.backend, "collector.backend")
        check(self.num_collectors >= 1, "collector.num_collectors", "an int >= 1", self.num_collectors)
        check(self.backend == "ray" or self.num_collectors == 1, "collector.num_collectors",
              "1 with collector.backend=local (local processes are collector_workers)", self.num_collectors)
        check(self.num_cpus > 0, "collector.num_cpus", "> 0", self.num_cpus)


@dataclass
class TrainConfig(RecipeConfig):
    """Schema of the ``train`` recipe (defaults: the paper's PPO values; *ours* for the rest).

    Budget
        total_agent_transitions: active-aircraft transitions to train on (paper: 2e6).
        max_iterations: stop after this many iterations as well (0: no limit; for tests and CI).
    Collection (*ours*, chosen for speed on 2 CPU cores, see ``bench/train_speed.py``)
        num_envs: parallel airspaces B (one batched env; split over the workers if several).
        rollout_steps: steps T per airspace per iteration; must divide ``env.horizon`` (so episode
            boundaries fall on iteration boundaries, see "Exact resume" in :mod:`torchrl_suas.training.loop`).
            One iteration is ``num_envs * rollout_steps`` env frames, ~17 active aircraft each.
        collector_workers: 1: ``Collector`` in this process; > 1: ``MultiSyncCollector`` processes.
        collector: :class:`CollectorConfig`, e.g. ``collector.backend=ray collector.num_collectors=2``.
    PPO (paper Section IV-A unless marked)
        epochs 8, lr 2.5e-4, gamma 0.99, lmbda 0.95, clip_epsilon 0.2, critic_coeff c_V 0.5,
        entropy_coeff c_H 0.1, loss_critic_type "l2" (the squared error of eq:robust_value_loss);
        minibatch_size: agent rows per gradient step (*ours*); max_grad_norm: gradient-norm clipping
            of the whole update (*ours*).
        entropy_schedule: ``constant`` (the paper) or ``linear`` (c_H annealed to 0 over the budget,
            :mod:`torchrl_suas.training.schedules`).
        lr_schedule: ``constant`` (the paper) or ``linear`` (the learning rate annealed to 0 over the
            budget, *ours*; :mod:`torchrl_suas.training.schedules`).
        normalize_advantage: standardise the advantages of the active aircraft of each batch (*ours*,
            common PPO practice; the paper does not say).
        value_norm: the critic predicts standardised returns (running mean/std of the GAE value
            targets, torchrl ``PopArtValueNorm`` with per-iteration decay ``value_norm_decay``) and
            is denormalised for GAE (*ours*, as in MAPPO). Without it the squared-error value loss
            on raw returns (~10x the policy loss) dominates the shared encoder's gradient.
    Model
        model: ``SUASActorCriticConfig`` overrides, e.g. ``model.hidden=128``.
    Checkpoints
        checkpoint_every: iterations between checkpoints, each written at the first episode
            boundary at or after that many iterations (0: every episode, i.e. every
            ``env.horizon / rollout_steps`` iterations); a final checkpoint is always written.
        resume: a checkpoint file (or a run folder: its ``checkpoints/latest.pt``) to continue. The
            run continues in the checkpoint's run folder if it is that folder's latest checkpoint;
            an earlier one is refused there (it would rewrite the later history) unless ``fork``.
        fork: continue from ``resume`` in a new run folder (``run_dir``, default
            ``<run>-fork-it<iteration>``) holding ``fork.json`` (parent checkpoint and iteration) and
            the parent's logs up to that checkpoint. A ``run_dir`` other than the checkpoint's run
            folder is a fork as well.
    """

    total_agent_transitions: int = 2_000_000
    max_iterations: int = 0
    num_envs: int = 16
    rollout_steps: int = 100
    collector_workers: int = 1
    collector: CollectorConfig = field(default_factory=CollectorConfig)
    epochs: int = 8
    minibatch_size: int = 1024
    lr: float = 2.5e-4
    gamma: float = 0.99
    lmbda: float = 0.95
    clip_epsilon: float = 0.2
    critic_coeff: float = 0.5
    entropy_coeff: float = 0.1
    loss_critic_type: str = "l2"
    max_grad_norm: float = 1.0
    entropy_schedule: str = "constant"
    lr_schedule: str = "constant"
    normalize_advantage: bool = True
    value_norm: bool = True
    value_norm_decay: float = 0.9
    model: dict = field(default_factory=dict)
    checkpoint_every: int = 0
    resume: str = ""
    fork: bool = False

    def __post_init__(self):
        super().__post_init__()
        for name in ("total_agent_transitions", "num_envs", "rollout_steps", "collector_workers", "epochs",
                     "minibatch_size"):
            check(getattr(self, name) >= 1, name, "an int >= 1", getattr(self, name))
        check(self.max_iterations >= 0, "max_iterations", ">= 0 (0: no limit)", self.max_iterations)
        check(self.checkpoint_every >= 0, "checkpoint_every", ">= 0 (0: every episode)", self.checkpoint_every)
        check(self.lr > 0, "lr", "> 0", self.lr)
        check(0 < self.gamma <= 1, "gamma", "in (0, 1]", self.gamma)
        check(0 <= self.lmbda <= 1, "lmbda", "in [0, 1]", self.lmbda)
        check(self.clip_epsilon > 0, "clip_epsilon", "> 0", self.clip_epsilon)
        check(self.critic_coeff > 0, "critic_coeff", "> 0", self.critic_coeff)
        check(self.entropy_coeff >= 0, "entropy_coeff", ">= 0", self.entropy_coeff)
        check(self.max_grad_norm > 0, "max_grad_norm", "> 0", self.max_grad_norm)
        check(0 <= self.value_norm_decay < 1, "value_norm_decay", "in [0, 1)", self.value_norm_decay)
        for name in ("entropy_schedule", "lr_schedule"):
            check(getattr(self, name) in SCHEDULES, name, f"one of {', '.join(SCHEDULES)}", getattr(self, name))
        check(self.loss_critic_type in ("l2", "l1", "smooth_l1"), "loss_critic_type", "one of l2, l1, smooth_l1",
              self.loss_critic_type)
        horizon = self.scenario().horizon
        check(horizon % self.rollout_steps == 0, "rollout_steps", f"a divisor of env.horizon = {horizon}",
              self.rollout_steps)
        check(self.num_envs % self.collector_workers == 0, "num_envs",
              f"a multiple of collector_workers = {self.collector_workers}", self.num_envs)
        check(self.device == "cpu" or self.collector_workers == 1, "collector_workers",
              "1 unless device=cpu", self.collector_workers)
        if self.collector.backend == "ray":
            check(self.collector_workers == 1, "collector_workers", "1 with collector.backend=ray "
                  "(the Ray collectors are collector.num_collectors)", self.collector_workers)
            check(self.num_envs % self.collector.num_collectors == 0, "num_envs",
                  f"a multiple of collector.num_collectors = {self.collector.num_collectors}", self.num_envs)
            check(self.device == "cpu", "device", "cpu with collector.backend=ray", self.device)
        self.model_config()  # validates model.*
        check(not self.fork or bool(self.resume), "fork", "used with resume=<checkpoint>", self.fork)
        if self.resume:
            checkpoint_path(self.resume, "resume", shipped=False)  # ConfigError if it does not exist

    def model_config(self) -> SUASActorCriticConfig:
        """The :class:`SUASActorCriticConfig` of ``model``; unknown fields and bad values are ConfigErrors."""
        valid = {f.name for f in dataclasses.fields(SUASActorCriticConfig)}
        unknown = sorted(set(self.model) - valid)
        if unknown:
            raise ConfigError(f"model.{unknown[0]}: unknown model field; valid fields: {', '.join(sorted(valid))}")
        try:
            return SUASActorCriticConfig.from_dict(dict(self.model))
        except (TypeError, ValueError) as err:
            raise ConfigError(str(err).replace("SUASActorCriticConfig.", "model.")) from None

    @property
    def iterations_per_episode(self) -> int:
        return self.scenario().horizon // self.rollout_steps

    @property
    def frames_per_batch(self) -> int:
        """Env frames (airspace steps) per iteration."""
        return self.num_envs * self.rollout_steps


@dataclass
class RobustConfig(TrainConfig):
    """Schema of the ``robust`` recipe: :class:`TrainConfig` plus the paper's phase-2 settings.

    teacher: the phase-1 checkpoint (file, run folder or shipped policy name such as ``nominal``) providing ``pi_theta_bar`` and ``V_phi_bar``.
    lambda_inv, lambda_anchor: weights of ``eq:full_actor_loss`` (paper: 0.01 each).
    inv_grad_through_clean: see :class:`~torchrl_suas.losses.RobustClipPPOLoss` (default true).
    curriculum: the R values (paper: 0, 0.05, 0.15, 0.25, 0.35, 0.5); curriculum_mode staged|sampled.
    attack: the training adversary (paper: first_order; ``mixed``: see attack_mix); kappa_dg: kappa of d_g in
        metres (ours: 60).
    kappa_scale: the training adversary's box is ``kappa_scale * airspace_kappa(kappa_dg)`` (*ours*; paper: 1).
        A value above 1 trains against a larger Omega(S) (``eq:uncertainty_set``) than the evaluation
        suite's, which always uses ``airspace_kappa(kappa_dg)``; the contaminated rollouts and the
        Xi of ``L_inv`` both come from the scaled box, :meth:`training_kappa`.
    attack_target: whose network ``attack`` differentiates: ``teacher`` (paper, frozen; ``policy_kl`` reads
        its actor), ``policy_critic`` (*ours*: the critic being trained; first_order or pgd) or
        ``policy_actor`` (*ours*: the actor being trained; policy_kl), :mod:`torchrl_suas.training.adversary`.
    attack_mix: with ``attack=mixed`` (*ours*), the evaluation-suite entries (``name@target``) of a
        mixed-strategy adversary: each agent's Xi comes from one entry drawn uniformly per agent and
        step (:class:`~torchrl_suas.transforms.MixedAttack`), e.g. the ``strongest`` suite's
        ``[first_order@teacher,first_order@policy_critic,pgd@policy_critic,policy_kl@policy_actor]``.
    attack_mix_compact: with ``attack=mixed``, run each entry only on the aircraft that drew it
        (*ours*; the same distribution of Xi from other random draws, at a lower cost per step:
        ``bench/mixture_cost.py``). Default false: the mixed-adversary runs shipped before this key
        existed reproduce bit for bit.
    warm_start: initialise (theta, phi) from the teacher instead of fresh weights.
    """

    teacher: str = ""
    lambda_inv: float = 0.01
    lambda_anchor: float = 0.01
    inv_grad_through_clean: bool = True
    curriculum: list = field(default_factory=lambda: list(PAPER_CURRICULUM))
    curriculum_mode: str = "staged"
    attack: str = "first_order"
    attack_target: str = "teacher"
    attack_mix: list = field(default_factory=list)
    attack_mix_compact: bool = False
    kappa_dg: float = 60.0
    kappa_scale: float = 1.0
    warm_start: bool = False

    def __post_init__(self):
        super().__post_init__()
        check(bool(self.teacher), "teacher", "a phase-1 checkpoint file, run folder or shipped policy name",
              self.teacher)
        teacher = check_loadable(self.teacher_path(), self.scenario(), "teacher")
        if self.warm_start and teacher.config != self.model_config():
            ours, theirs = self.model_config().to_dict(), teacher.config.to_dict()
            diff = ", ".join(f"model.{k}: teacher {theirs[k]!r}, this run {ours[k]!r}" for k in ours if ours[k] != theirs[k])
            raise ConfigError(f"warm_start: the teacher's architecture differs ({diff}); set model.* to the "
                              "teacher's or warm_start=false")
        check(self.lambda_inv >= 0, "lambda_inv", ">= 0", self.lambda_inv)
        check(self.lambda_anchor >= 0, "lambda_anchor", ">= 0", self.lambda_anchor)
        check(len(self.curriculum) > 0 and all(0.0 <= float(r) <= 1.0 for r in self.curriculum), "curriculum",
              "a non-empty list of R values in [0, 1]", self.curriculum)
        check(self.curriculum_mode in CURRICULUM_MODES, "curriculum_mode", "staged or sampled",
              self.curriculum_mode)
        check(self.kappa_dg >= 0, "kappa_dg", ">= 0 m", self.kappa_dg)
        check(self.kappa_scale > 0, "kappa_scale", "> 0", self.kappa_scale)
        check(self.attack in ATTACKS or self.attack == MIXED, "attack", f"one of {sorted([*ATTACKS, MIXED])}",
              self.attack)
        check(self.attack_target in ATTACK_TARGETS, "attack_target", " or ".join(ATTACK_TARGETS), self.attack_target)
        if self.attack == MIXED:
            check(self.attack_target == "teacher", "attack_target",
                  "teacher with attack=mixed (each attack_mix entry names its own target)", self.attack_target)
            try:
                specs = self.adversary()
            except ValueError as err:
                raise ConfigError(f"attack_mix: {err} (a list of suite entries, e.g. [first_order@teacher,"
                                  "policy_kl@policy_actor])") from None
            stateful = [s.label for s in specs if ATTACKS[s.name].stateful]
            check(not stateful, "attack_mix", "stateless attacks (a per-step draw breaks a persistent one)",
                  stateful)
            learner = [f"the attack_mix entry {s.label}" for s in specs if s.white_box]
        else:
            check(not self.attack_mix, "attack_mix", "empty unless attack=mixed", self.attack_mix)
            check(not self.attack_mix_compact, "attack_mix_compact", "false unless attack=mixed",
                  self.attack_mix_compact)
            if self.attack_target != "teacher":
                fits = [name for name, targets in TARGETS.items() if self.attack_target in targets]
                check(self.attack in fits, "attack", f"{' or '.join(fits)} with attack_target={self.attack_target}",
                      self.attack)
            learner = [f"attack_target={self.attack_target}"] if self.attack_target != "teacher" else []
        if learner:
            check(self.collector.backend == "local", "collector.backend",
                  f"local with {learner[0]} (the attack reads the learner's network)", self.collector.backend)
        check(self.collector_workers == 1, "collector_workers",
              "1 (the curriculum sets corruption_prob on the collector's env in this process)", self.collector_workers)

    def adversary(self) -> list[AttackSpec]:
        """The training adversary as suite entries: those of ``attack_mix`` (``attack=mixed``), else
        the one entry ``(attack, attack_target)`` (no target for an attack that differentiates nothing)."""
        if self.attack == MIXED:
            return parse_suite(list(self.attack_mix))
        return [AttackSpec(self.attack, self.attack_target if self.attack in TARGETS else None)]

    def training_kappa(self) -> torch.Tensor:
        """The training adversary's box, ``kappa_scale * airspace_kappa(kappa_dg)``: the bound of
        Omega(S) (``eq:uncertainty_set``) for the contaminated rollouts and the Xi of ``L_inv``."""
        return self.kappa_scale * airspace_kappa(kappa_dg=self.kappa_dg)

    def teacher_path(self) -> Path:
        """The teacher's checkpoint: a file, a run folder's latest checkpoint, or a shipped policy."""
        return checkpoint_path(self.teacher, "teacher")


@dataclass
class AdversaryConfig(TrainConfig):
    """Schema of the ``adversary`` recipe (*ours*): PPO of a learned adversary (PA-AD's director)
    against a fixed ``victim`` (:func:`~torchrl_suas.training.phases.train_adversary`).

    The director is the Fig. 2 actor-critic on the true state; its actions are the target actions
    that :class:`~torchrl_suas.transforms.VictimTransform` pushes the victim towards, inside the box
    of ``eq:uncertainty_set``; its reward is minus the separation part of ``eq:reward``. Every
    :class:`TrainConfig` key applies (budget, PPO values, checkpoints, resume), with ``entropy_coeff``
    0.01 (the tuned preset's) by default.

    victim: the attacked policy (file, run folder or shipped name).
    victim_mode: how the victim acts in training: ``sampled`` (default) or ``greedy``.
    corruption_prob: R of ``eq:r_contam`` during training (default 1: every step is the director's).
    kappa_dg: the along-route distance bound of the box (m; 60, as the evaluation's).
    attack_steps: gradient steps of the targeted attack that realises a target (default 5).
    """

    entropy_coeff: float = 0.01
    victim: str = ""
    victim_mode: str = "sampled"
    corruption_prob: float = 1.0
    kappa_dg: float = 60.0
    attack_steps: int = 5

    def __post_init__(self):
        super().__post_init__()
        check(bool(self.victim), "victim", "a trained policy's checkpoint file, run folder or shipped name", self.victim)
        check_loadable(self.victim_path(), self.scenario(), "victim")
        check(self.victim_mode in VICTIM_MODES, "victim_mode", " or ".join(VICTIM_MODES), self.victim_mode)
        check(0.0 < self.corruption_prob <= 1.0, "corruption_prob", "in (0, 1]", self.corruption_prob)
        check(self.kappa_dg >= 0, "kappa_dg", ">= 0 m", self.kappa_dg)
        check(self.attack_steps >= 1, "attack_steps", ">= 1", self.attack_steps)
        check(self.scenario().lambda_delay == 0, "env.lambda_delay",
              "0 (the adversary's reward is eq:reward's separation part)", self.scenario().lambda_delay)
        check(self.collector_workers == 1 and self.collector.backend == "local", "collector_workers",
              "1 with collector.backend=local (the victim runs in the collector's env in this process)",
              self.collector_workers)

    def victim_path(self) -> Path:
        """The victim's checkpoint: a file, a run folder's latest checkpoint, or a shipped policy."""
        return checkpoint_path(self.victim, "victim")
