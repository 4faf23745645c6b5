"""Phase-2 recipe: robust PPO under R-contaminated observations (the paper's Algorithm 1).

``torchrl-suas robust teacher=<phase-1 checkpoint or run folder> key=value ...``

It reuses the phase-1 loop (:func:`torchrl_suas.recipes.train.train`) and swaps three parts:

- the env: :class:`~torchrl_suas.envs.AirspaceEnv` + :class:`~torchrl_suas.transforms.GPSSpoofTransform`
  driven by the frozen teacher critic ``V_phi_bar`` throughout (``eq:nominal_teacher_adv_state``);
- the loss: :class:`~torchrl_suas.losses.RobustClipPPOLoss` with the frozen teacher actor
  ``pi_theta_bar`` (``eq:total_loss``); its value loss is on the observed, possibly corrupted,
  observation (``eq:robust_value_loss``), and GAE runs on the realised contaminated rollouts;
- a curriculum hook setting ``corruption_prob`` each iteration (Algorithm 1, line 7): ``staged``
  (default) walks the list ``curriculum`` in equal shares of the budget; ``sampled`` draws one value
  per iteration from a generator seeded by ``(seed, iteration)`` (so a resumed run draws the same).

The trained parameters ``(theta, phi)`` are freshly initialised, as in the paper (``warm_start=true``
copies the teacher instead).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

import torch
from torchrl.envs import TransformedEnv

from torchrl_suas.losses import RobustClipPPOLoss
from torchrl_suas.recipes.config import ConfigError, check
from torchrl_suas.recipes.policies import check_loadable, load_actor_critic
from torchrl_suas.recipes.train import TrainConfig, TrainHook, episode_seed, make_env, make_loss, resolve_checkpoint, train
from torchrl_suas.transforms import GPSSpoofTransform, airspace_kappa

RECIPE = "robust"
PAPER_CURRICULUM = (0.0, 0.05, 0.15, 0.25, 0.35, 0.5)


@dataclass
class RobustConfig(TrainConfig):
    """Schema of the ``robust`` recipe: :class:`TrainConfig` plus the paper's phase-2 settings.

    teacher: the phase-1 checkpoint (file, run folder or shipped policy name such as ``nominal``) providing ``pi_theta_bar`` and ``V_phi_bar``.
    lambda_inv, lambda_anchor: weights of ``eq:full_actor_loss`` (paper: 0.01 each).
    inv_grad_through_clean: see :class:`~torchrl_suas.losses.RobustClipPPOLoss` (default true).
    curriculum: the R values (paper: 0, 0.05, 0.15, 0.25, 0.35, 0.5); curriculum_mode staged|sampled.
    attack: the training adversary (paper: first_order); kappa_dg: kappa of d_g in metres (ours: 60).
    warm_start: initialise (theta, phi) from the teacher instead of fresh weights.
    """

    teacher: str = ""
    lambda_inv: float = 0.01
    lambda_anchor: float = 0.01
    inv_grad_through_clean: bool = True
    curriculum: list = field(default_factory=lambda: list(PAPER_CURRICULUM))
    curriculum_mode: str = "staged"
    attack: str = "first_order"
    kappa_dg: float = 60.0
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
        check(self.curriculum_mode in ("staged", "sampled"), "curriculum_mode", "staged or sampled",
              self.curriculum_mode)
        check(self.kappa_dg >= 0, "kappa_dg", ">= 0 m", self.kappa_dg)
        check(self.collector_workers == 1, "collector_workers",
              "1 (the curriculum sets corruption_prob on the collector's env in this process)", self.collector_workers)

    def teacher_path(self):
        """The teacher's checkpoint: a file, a run folder's latest checkpoint, or a shipped policy."""
        from torchrl_suas.pretrained import shipped_path

        if not Path(self.teacher).exists() and shipped_path(self.teacher) is not None:
            return shipped_path(self.teacher)
        return resolve_checkpoint(self.teacher, key="teacher")


def make_robust_env(cfg: RobustConfig, num_envs: int | None = None, seed: int | None = None):
    """``AirspaceEnv`` + ``GPSSpoofTransform`` whose gradient comes from the frozen teacher critic."""
    base = make_env(cfg, num_envs, seed)
    teacher = load_actor_critic(cfg.teacher_path(), base, device=cfg.device)
    spoof = GPSSpoofTransform(teacher.critic, kappa=airspace_kappa(kappa_dg=cfg.kappa_dg), corruption_prob=0.0,
                              attack=cfg.attack, seed=cfg.seed if seed is None else seed)
    return TransformedEnv(base, spoof)


def make_robust_loss(cfg: RobustConfig, ac, teacher_policy):
    return make_loss(cfg, ac, RobustClipPPOLoss, teacher_actor=teacher_policy, lambda_inv=cfg.lambda_inv,
                     lambda_anchor=cfg.lambda_anchor, inv_grad_through_clean=cfg.inv_grad_through_clean)


def curriculum_value(cfg: RobustConfig, agent_transitions: int, iteration: int) -> float:
    """R for the next iteration (Algorithm 1, line 7: ``R ~ curriculum``)."""
    values = [float(r) for r in cfg.curriculum]
    if cfg.curriculum_mode == "sampled":
        gen = torch.Generator().manual_seed(episode_seed(cfg.seed, 1_000_003 + iteration))
        return values[int(torch.randint(len(values), (), generator=gen))]
    progress = min(agent_transitions / cfg.total_agent_transitions, 1.0 - 1e-12)
    return values[int(progress * len(values))]


class CurriculumHook(TrainHook):
    """Sets the transform's ``corruption_prob`` before each collection; reseeds it every episode."""

    name = "curriculum"

    def on_iteration_start(self, ctx) -> None:
        transform = ctx.env.transform
        if ctx.state.steps_into_episode == 0:  # the loop has just started a new episode
            transform.set_seed(episode_seed(ctx.cfg.seed + 7919, ctx.state.episodes_started))
        transform.corruption_prob = curriculum_value(ctx.cfg, ctx.state.agent_transitions, ctx.state.iteration)

    def on_iteration_end(self, ctx, metrics: dict) -> None:
        metrics["train/corruption_prob"] = float(ctx.env.transform.corruption_prob.mean())


def run(cfg: RobustConfig) -> dict:
    """The ``robust`` recipe (Algorithm 1, phase 2); returns :func:`train`'s summary."""
    probe = make_env(cfg, 1)
    teacher = load_actor_critic(cfg.teacher_path(), probe, device=cfg.device)

    def init_model(ac):
        if cfg.warm_start:
            ac.operator.load_state_dict(teacher.operator.state_dict())

    return train(cfg, recipe=RECIPE, env_factory=make_robust_env,
                 loss_factory=functools.partial(make_robust_loss, teacher_policy=teacher.policy),
                 hooks=[CurriculumHook()], init_model=init_model)
