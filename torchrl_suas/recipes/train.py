"""Phase-1 recipe: nominal PPO of the shared attention actor-critic (paper Section III-B, IV-A).

``torchrl-suas train key=value ...`` (or :func:`run`) trains the Fig. 2 actor-critic on clean
observations (``R = 0``) with TorchRL parts only:

- a :class:`~torchrl.collectors.Collector` over the batched :class:`~torchrl_suas.envs.AirspaceEnv`
  (``collector_workers > 1``: a multi-process ``MultiSyncCollector``, one batched env per worker);
- advantages by :class:`~torchrl.objectives.value.GAE` (lambda = 0.95, gamma = 0.99) on the
  ``[B, T, N]`` collector batch, with values computed on active aircraft only; by default the critic
  predicts standardised returns (torchrl ``PopArtValueNorm`` over the value targets, denormalised
  for GAE), so the squared-error value loss does not swamp the shared encoder's gradient;
- padded aircraft slots are dropped *before* the PPO epochs: the batch is flattened to agent rows
  and only rows with ``("agents", "mask")`` True are kept; advantages are normalised over those rows;
- a :class:`~torchrl.data.TensorDictReplayBuffer` with ``SamplerWithoutReplacement`` serves the
  minibatches of ``epochs`` passes; :class:`~torchrl.objectives.ClipPPOLoss` (epsilon 0.2, c_V 0.5,
  c_H 0.1, squared-error value loss of ``eq:robust_value_loss``), Adam (lr 2.5e-4), gradient-norm
  clipping. ``loss.loss_mask_key`` is the active-aircraft mask as well (a no-op after the row drop,
  kept so the loss is safe on unfiltered data too).

Budget and counters. The budget ``total_agent_transitions`` (paper: 2e6) counts transitions of
*active* aircraft; ``env_frames`` counts airspace steps (``num_envs * rollout_steps`` per iteration).
Both are logged.

NMAC rate. The live rate (progress bar, ``train/nmac_per_1k_agent_steps``) is NMAC events per 1000
active agent-steps of the batch (available every iteration); ``episode/nmac_events`` (NMAC events
per completed episode, the paper's metric) is logged whenever airspaces complete an episode.

Exact resume. Each iteration collects ``rollout_steps`` steps of every airspace, and
``rollout_steps`` divides the horizon, so episode boundaries fall on iteration boundaries. At every
episode boundary the env is reseeded from ``(seed, episode index)`` and reset, so an episode depends
only on that seed, the policy weights and the global torch RNG (action sampling). Checkpoints are
written only at episode boundaries (the first boundary at or after every ``checkpoint_every``
iterations) and at the end, and hold the model, optimiser, value normaliser, global RNG states
(torch, numpy, python; the replay sampler uses the global torch RNG), counters, hook states and the
resolved config. Resuming from a
periodic checkpoint therefore reproduces the uninterrupted run bit for bit on CPU (single-process
collector; with ``collector_workers > 1`` action sampling happens in worker processes whose RNGs are
not checkpointed). A resume from a mid-episode (final) checkpoint starts a new episode.

Reuse (phase 2). :func:`train` takes an ``env_factory`` (e.g. appending a GPSSpoofTransform), a
``loss_factory`` (e.g. :class:`~torchrl_suas.losses.RobustClipPPOLoss` via :func:`make_loss`) and
:class:`TrainHook` objects (e.g. a curriculum setting ``corruption_prob`` in
:meth:`TrainHook.on_iteration_start`); the loop, checkpoints, resume, logging and progress bar are
shared. A hook that should survive a resume exactly must be a function of ``ctx.state`` or save its
own state in :meth:`TrainHook.state_dict`.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import shutil
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictSequential
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.data import TensorDictReplayBuffer
from torchrl.data.replay_buffers.storages import TensorStorage
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.envs import EnvBase
from torchrl.envs.utils import ExplorationType
from torchrl.modules import PopArtValueNorm, ValueNorm
from torchrl.objectives import ClipPPOLoss, ValueEstimators
from torchrl.objectives.value import GAE

from torchrl_suas.envs import AirspaceEnv
from torchrl_suas.models import (
    ACTION_KEY,
    LOG_PROB_KEY,
    LOGITS_KEY,
    VALUE_KEY,
    SUASActorCritic,
    SUASActorCriticConfig,
    make_actor_critic,
)
from torchrl_suas.recipes.checkpoint import (
    CheckpointError,
    get_rng_state,
    load_checkpoint,
    load_state_dict_checked,
    save_checkpoint,
    set_rng_state,
)
from torchrl_suas.recipes.common import finish_run, make_logger, prepare_run
from torchrl_suas.recipes.config import ConfigError, RecipeConfig, check, to_dict, with_added_defaults
from torchrl_suas.recipes.run_folder import RunFolderError, check_run_dir
from torchrl_suas.recipes.policies import MODEL_STATE_KEY, checkpoint_metadata, model_from_metadata
from torchrl_suas.training import ENTROPY_SCHEDULES, entropy_coeff_at, policy_statistics, term_gradient_norms

__all__ = [
    "ADVANTAGE_KEY",
    "VALUE_TARGET_KEY",
    "MASK_KEY",
    "TrainConfig",
    "TrainState",
    "TrainHook",
    "TrainContext",
    "run",
    "train",
    "make_env",
    "make_model",
    "make_loss",
    "make_advantage",
    "make_optimizer",
    "make_value_norm",
    "make_collector",
    "collector_policy",
    "start_episode",
    "normalize_advantage",
    "save_training_checkpoint",
    "compute_advantages",
    "active_rows",
    "prepare_batch",
    "ppo_update",
    "batch_stats",
    "episode_seed",
    "resolve_checkpoint",
]

RECIPE = "train"
AGENTS = "agents"
MASK_KEY = (AGENTS, "mask")
REWARD_KEY = (AGENTS, "reward")
DONE_KEY = (AGENTS, "done")
TERMINATED_KEY = (AGENTS, "terminated")
ADVANTAGE_KEY = (AGENTS, "advantage")
VALUE_TARGET_KEY = (AGENTS, "value_target")
EMBEDDING_NAME = "embedding"

#: Config fields that may differ between a checkpoint and the run resuming it (they do not change
#: what is computed). Everything else must match, or the resume is a CheckpointError.
RESUME_MUTABLE = ("run_dir", "resume", "progress", "logger", "threads", "device", "total_agent_transitions",
                  "max_iterations", "checkpoint_every", "overwrite", "fork")


# --------------------------------------------------------------------------------------- config
@dataclass
class TrainConfig(RecipeConfig):
    """Schema of the ``train`` recipe (defaults: the paper's PPO values; *ours* for the rest).

    Budget
        total_agent_transitions: active-aircraft transitions to train on (paper: 2e6).
        max_iterations: stop after this many iterations as well (0: no limit; for tests and CI).
    Collection (*ours*, chosen for speed on 2 CPU cores, see ``bench/train_speed.py``)
        num_envs: parallel airspaces B (one batched env; split over the workers if several).
        rollout_steps: steps T per airspace per iteration; must divide ``env.horizon`` (so episode
            boundaries fall on iteration boundaries, see "Exact resume" in the module docstring).
            One iteration is ``num_envs * rollout_steps`` env frames, ~17 active aircraft each.
        collector_workers: 1: ``Collector`` in this process; > 1: ``MultiSyncCollector`` processes.
    PPO (paper Section IV-A unless marked)
        epochs 8, lr 2.5e-4, gamma 0.99, lmbda 0.95, clip_epsilon 0.2, critic_coeff c_V 0.5,
        entropy_coeff c_H 0.1, loss_critic_type "l2" (the squared error of eq:robust_value_loss);
        minibatch_size: agent rows per gradient step (*ours*); max_grad_norm: gradient-norm clipping
            of the whole update (*ours*).
        entropy_schedule: ``constant`` (the paper) or ``linear`` (c_H annealed to 0 over the budget,
            :mod:`torchrl_suas.training.schedules`).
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
        check(self.entropy_schedule in ENTROPY_SCHEDULES, "entropy_schedule", f"one of {', '.join(ENTROPY_SCHEDULES)}",
              self.entropy_schedule)
        check(self.loss_critic_type in ("l2", "l1", "smooth_l1"), "loss_critic_type", "one of l2, l1, smooth_l1",
              self.loss_critic_type)
        horizon = self.scenario().horizon
        check(horizon % self.rollout_steps == 0, "rollout_steps", f"a divisor of env.horizon = {horizon}",
              self.rollout_steps)
        check(self.num_envs % self.collector_workers == 0, "num_envs",
              f"a multiple of collector_workers = {self.collector_workers}", self.num_envs)
        check(self.device == "cpu" or self.collector_workers == 1, "collector_workers",
              "1 unless device=cpu", self.collector_workers)
        self.model_config()  # validates model.*
        check(not self.fork or bool(self.resume), "fork", "used with resume=<checkpoint>", self.fork)
        if self.resume:
            resolve_checkpoint(self.resume)  # ConfigError if it does not exist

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


def resolve_checkpoint(path: str | Path, key: str = "resume") -> Path:
    """A checkpoint file, or ``<run folder>/checkpoints/latest.pt``; a ConfigError naming ``key`` if
    neither exists."""
    path = Path(path)
    if path.is_dir():
        path = path / "checkpoints" / "latest.pt"
    if not path.is_file():
        raise ConfigError(f"{key}: must be an existing checkpoint file or run folder, got {str(path)!r}")
    return path


# ------------------------------------------------------------------------------ building parts
def make_env(cfg: TrainConfig, num_envs: int | None = None, seed: int | None = None) -> EnvBase:
    """The training env: an :class:`AirspaceEnv` with ``num_envs`` airspaces of scenario ``cfg.env``."""
    return AirspaceEnv(cfg.scenario(), batch_size=[num_envs or cfg.num_envs], device=cfg.device,
                       seed=cfg.seed if seed is None else seed)


def make_model(cfg: TrainConfig, env: EnvBase) -> SUASActorCritic:
    """The Fig. 2 shared actor-critic for ``env`` (architecture ``cfg.model``)."""
    return make_actor_critic(env, config=cfg.model_config(), device=cfg.device)


def _set_ppo_keys(module) -> None:
    module.set_keys(reward=REWARD_KEY, done=DONE_KEY, terminated=TERMINATED_KEY, value=VALUE_KEY,
                    advantage=ADVANTAGE_KEY, value_target=VALUE_TARGET_KEY)


def make_loss(cfg: TrainConfig, ac: SUASActorCritic, loss_cls: type = ClipPPOLoss, **kwargs) -> ClipPPOLoss:
    """``loss_cls`` (``ClipPPOLoss`` or a subclass) with the paper's coefficients and multi-agent keys.

    Extra ``kwargs`` go to ``loss_cls`` (e.g. ``teacher_actor=..., lambda_inv=0.01``). The loss mask is
    the active-aircraft mask; advantages are expected in the data (see :func:`prepare_batch`).
    """
    loss = loss_cls(ac.policy, ac.critic, clip_epsilon=cfg.clip_epsilon, entropy_coeff=cfg.entropy_coeff,
                    critic_coeff=cfg.critic_coeff, loss_critic_type=cfg.loss_critic_type,
                    normalize_advantage=False, **kwargs)
    _set_ppo_keys(loss)
    loss.set_keys(action=ACTION_KEY, sample_log_prob=LOG_PROB_KEY)
    loss.loss_mask_key = MASK_KEY
    loss.make_value_estimator(ValueEstimators.GAE, gamma=cfg.gamma, lmbda=cfg.lmbda)
    return loss


def make_advantage(cfg: TrainConfig) -> GAE:
    """GAE(gamma, lambda) reading precomputed (masked) values; see :func:`compute_advantages`."""
    gae = GAE(gamma=cfg.gamma, lmbda=cfg.lmbda, value_network=None, device=torch.device(cfg.device))
    _set_ppo_keys(gae)
    return gae


def make_value_norm(cfg: TrainConfig) -> ValueNorm | None:
    """The running value-target normaliser (``None`` if ``cfg.value_norm`` is off)."""
    if not cfg.value_norm:
        return None
    return PopArtValueNorm(shape=1, beta=cfg.value_norm_decay, device=torch.device(cfg.device))


def make_optimizer(cfg: TrainConfig, loss: torch.nn.Module) -> torch.optim.Optimizer:
    return torch.optim.Adam(loss.parameters(), lr=cfg.lr)


def collector_policy(ac: SUASActorCritic) -> TensorDictSequential:
    """The actor as run by the collector: writes action, log-prob and logits (not the embedding)."""
    return TensorDictSequential(ac.policy, selected_out_keys=[ACTION_KEY, LOG_PROB_KEY, LOGITS_KEY])


EnvFactory = Callable[..., EnvBase]


def make_collector(cfg: TrainConfig, env_factory: EnvFactory, policy, env: EnvBase | None = None):
    """A ``Collector`` (``collector_workers == 1``, over ``env`` if given) or a ``MultiSyncCollector``.

    Endless (``total_frames=-1``): :func:`train` stops on its own budget. Batches are
    ``[num_envs, rollout_steps]`` with the last dim named ``"time"``.
    """
    common = dict(frames_per_batch=cfg.frames_per_batch, total_frames=-1, exploration_type=ExplorationType.RANDOM,
                  auto_register_policy_transforms=False)
    if cfg.collector_workers == 1:
        env = env if env is not None else env_factory(cfg, cfg.num_envs)
        return Collector(env, policy, device=cfg.device, **common)
    per_worker = cfg.num_envs // cfg.collector_workers
    factories = [functools.partial(env_factory, cfg, per_worker, cfg.seed + i) for i in range(cfg.collector_workers)]
    return MultiSyncCollector(factories, policy, device=cfg.device, cat_results=0, **common)


def episode_seed(seed: int, episode: int) -> int:
    """The env seed of episode ``episode`` of a run seeded ``seed`` (a 31-bit SeedSequence draw: collector
    workers also seed numpy with it)."""
    return int(np.random.SeedSequence([int(seed), int(episode)]).generate_state(1, dtype=np.uint32)[0]) & 0x7FFFFFFF


def start_episode(collector, seed: int, episode: int) -> None:
    """Reseed the collector's env(s) from ``(seed, episode)`` and reset them (a new episode)."""
    collector.set_seed(episode_seed(seed, episode))
    collector.reset()


# ------------------------------------------------------------------------------- one iteration
@torch.no_grad()
def _masked_values(critic, agents: TensorDictBase, mask: torch.Tensor, value_key) -> torch.Tensor:
    """``V`` of the rows of ``agents [*lead]`` where ``mask [*lead]``; zeros elsewhere. ``[*lead, 1]``."""
    in_keys = []
    for key in critic.in_keys:
        if not (isinstance(key, tuple) and key[0] == AGENTS):
            raise ValueError(f"critic input {key!r} is not under {AGENTS!r}")
        in_keys.append(key[1:] if len(key) > 2 else key[1])
    sub = agents.select(*in_keys)
    sub.names = None
    sub = sub[mask]
    out = critic(TensorDict({AGENTS: sub}, batch_size=sub.batch_size))
    value = out.get(value_key)
    full = torch.zeros(*mask.shape, value.shape[-1], dtype=value.dtype, device=value.device)
    full[mask] = value
    return full


def compute_advantages(data: TensorDictBase, critic, gae: GAE, mask_key=MASK_KEY,
                       value_norm: ValueNorm | None = None) -> TensorDictBase:
    """GAE on the ``[B, T]`` collector batch (per-agent ``[B, T, N, 1]`` signals), in place.

    Values are computed on active aircraft only (``mask_key`` for ``V(s_t)``, the next mask for
    ``V(s_{t+1})``) and are zero on padded slots, so whatever a padded slot holds cannot reach an
    active aircraft's advantage: an aircraft's trajectory is cut by its per-agent ``terminated`` on
    arrival, and a new aircraft in a slot starts at a row whose predecessor is padded.

    With ``value_norm`` the critic's outputs are denormalised for GAE; the normaliser is then
    updated with the active aircraft's value targets, and the stored targets (and values) are
    normalised, i.e. in the critic's output space, for the value loss.
    """
    value_key = gae.tensor_keys.value
    agents = data.get(AGENTS)
    mask = agents.get(mask_key[1:])
    value = _masked_values(critic, agents, mask, value_key)
    # padded slots' rewards are zeroed, so that no non-finite garbage enters the GAE recursion
    reward_key = ("next",) + tuple(gae.tensor_keys.reward)
    reward = data.get(reward_key)
    data.set(reward_key, torch.where(mask.reshape(*mask.shape, *[1] * (reward.ndim - mask.ndim)), reward,
                                     torch.zeros((), dtype=reward.dtype, device=reward.device)))
    next_agents = data.get(("next", AGENTS))
    next_mask = next_agents.get(mask_key[1:])
    next_value = _masked_values(critic, next_agents, next_mask, value_key)
    if value_norm is not None:
        value = _denormalize(value_norm, value, mask)
        next_value = _denormalize(value_norm, next_value, next_mask)
    data.set(value_key, value)
    data.set(("next",) + tuple(value_key), next_value)
    with torch.no_grad():
        gae(data)
        if value_norm is not None:
            target_key = gae.tensor_keys.value_target
            target = data.get(target_key)
            value_norm.update(target[mask])
            data.set(target_key, value_norm.normalize(target))
            data.set(value_key, value_norm.normalize(value))
    return data


def _denormalize(value_norm: ValueNorm, value: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    m = mask.unsqueeze(-1)
    return torch.where(m, value_norm.denormalize(value), torch.zeros((), dtype=value.dtype, device=value.device))


def active_rows(data: TensorDictBase, mask_key=MASK_KEY, exclude: Sequence[str] = (EMBEDDING_NAME,)) -> TensorDict:
    """Flatten ``data[AGENTS]`` ``[B, T, N]`` to agent rows and keep the active ones: ``[M]``.

    The result is ``{"agents": <rows>}`` so the policy and loss keys stay ``("agents", ...)``; every
    entry under ``"agents"`` is kept (e.g. a transform's clean/adversarial observations).
    """
    agents = data.get(AGENTS).exclude(*exclude)
    agents.names = None
    flat = agents.reshape(-1)
    rows = flat[flat.get(mask_key[1:])]
    return TensorDict({AGENTS: rows}, batch_size=rows.batch_size, device=rows.device)


def normalize_advantage(rows: TensorDictBase, key=ADVANTAGE_KEY, eps: float = 1e-8) -> None:
    """Standardise the advantages of ``rows`` (active aircraft only) in place."""
    adv = rows.get(key)
    if adv.numel() > 1:
        rows.set(key, (adv - adv.mean()) / (adv.std(correction=0) + eps))


def prepare_batch(data: TensorDictBase, critic, gae: GAE, mask_key=MASK_KEY,
                  value_norm: ValueNorm | None = None, normalize: bool = True) -> TensorDict:
    """GAE on the collector batch, then the active agent rows (advantages standardised if ``normalize``)."""
    compute_advantages(data, critic, gae, mask_key, value_norm)
    rows = active_rows(data, mask_key)
    if normalize:
        normalize_advantage(rows)
    return rows


def ppo_update(cfg: TrainConfig, rows: TensorDictBase, loss: ClipPPOLoss, optimizer: torch.optim.Optimizer,
               groups: dict | None = None) -> dict:
    """``cfg.epochs`` passes over ``rows`` in minibatches (replay buffer, sampling without replacement).

    Each step minimises the sum of the loss's ``loss_*`` entries, with gradient-norm clipping; a
    non-finite loss term or gradient raises ``FloatingPointError`` (naming the terms) before the step.
    Returns the mean of every loss output and of ``grad_norm`` over the steps and, with parameter
    ``groups``, the per-term gradient norms of the first minibatch (``grad/<term>/<group>``,
    :func:`~torchrl_suas.training.term_gradient_norms`).
    """
    n = rows.numel()
    if n == 0:
        return {}
    # the rows themselves are the storage (no copy); a fresh sampler per iteration
    rb = TensorDictReplayBuffer(storage=TensorStorage(rows), sampler=SamplerWithoutReplacement(),
                                batch_size=min(cfg.minibatch_size, n))
    params = [p for group in optimizer.param_groups for p in group["params"]]
    sums: dict[str, float] = {}
    steps = 0
    term_norms: dict[str, float] = {}
    for _ in range(cfg.epochs):
        for batch in rb:
            out = loss(batch)
            if groups and steps == 0:
                term_norms = term_gradient_norms(out, groups)
            total = sum(v for k, v in out.items() if k.startswith("loss_"))
            if not torch.isfinite(total):
                bad = [k for k, v in out.items() if k.startswith("loss_") and not torch.isfinite(v).all()]
                raise FloatingPointError(f"non-finite loss term(s) {bad} at gradient step {steps}: the update is "
                                         "not applied; the run folder keeps its last good checkpoint")
            optimizer.zero_grad(set_to_none=True)
            total.backward()
            grad_norm = torch.nn.utils.clip_grad_norm_(params, cfg.max_grad_norm)
            if not torch.isfinite(grad_norm):
                raise FloatingPointError(f"non-finite gradient (norm {float(grad_norm)}) at gradient step {steps}: "
                                         "the update is not applied; the run folder keeps its last good checkpoint")
            optimizer.step()
            steps += 1
            values = {k: v.detach().float().mean() for k, v in out.items() if isinstance(v, torch.Tensor)}
            values["loss_total"] = total.detach()
            values["grad_norm"] = grad_norm.detach()
            for k, v in values.items():
                sums[k] = sums.get(k, 0.0) + float(v)
    return {k: v / steps for k, v in sums.items()} | {"gradient_steps": steps} | term_norms


@torch.no_grad()
def batch_stats(data: TensorDictBase, mask_key=MASK_KEY) -> dict:
    """Counters and safety statistics of one collector batch.

    ``agent_transitions`` (active aircraft), ``env_frames``, ``reward`` (mean per active agent-step),
    ``nmac_events`` in the batch and ``nmac_per_1k_agent_steps``; for airspaces that completed an
    episode in the batch, ``episodes`` and the mean ``episode/<metric>`` of those episodes.
    """
    mask = data.get(mask_key)
    n_active = int(mask.sum())
    reward = data.get(("next",) + REWARD_KEY).squeeze(-1)
    nmac = float((data.get(("next", "episode", "nmac_events")) - data.get(("episode", "nmac_events"))).sum())
    out = {
        "agent_transitions": n_active,
        "env_frames": data.numel(),
        "reward": float(reward[mask].mean()) if n_active else float("nan"),
        "nmac_events": nmac,
        "nmac_per_1k_agent_steps": 1000.0 * nmac / max(n_active, 1),
        "active_aircraft": n_active / max(data.numel(), 1),
    }
    done = data.get(("next", "done")).reshape(data.shape)
    n_done = int(done.sum())
    out["episodes"] = n_done
    if n_done:
        episode = data.get(("next", "episode"))[done]
        for key, value in episode.items():
            finite = value[torch.isfinite(value)]
            if finite.numel():
                out[f"episode/{key}"] = float(finite.float().mean())
    return out


# --------------------------------------------------------------------------------- the loop
@dataclass
class TrainState:
    """Counters of a run; checkpointed and restored on resume."""

    iteration: int = 0
    agent_transitions: int = 0
    env_frames: int = 0
    episodes_started: int = 0
    episodes_completed: int = 0
    steps_into_episode: int = 0
    last_checkpoint_iteration: int = 0
    wall_time: float = 0.0

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass
class TrainContext:
    """What hooks see. ``env`` is the collector's env (``None`` with multi-process collectors)."""

    cfg: TrainConfig
    run_dir: Path
    ac: SUASActorCritic
    loss: ClipPPOLoss
    optimizer: torch.optim.Optimizer
    collector: Any
    env: EnvBase | None
    gae: GAE
    value_norm: ValueNorm | None
    logger: Any
    state: TrainState
    metrics: dict = field(default_factory=dict)


class TrainHook:
    """Extension points of :func:`train` (no-ops by default).

    - :meth:`on_iteration_start`: before collecting (e.g. set this iteration's ``corruption_prob``);
    - :meth:`on_batch`: after collecting, before GAE (may modify the batch in place);
    - :meth:`on_iteration_end`: after the update; may add entries to ``metrics`` (they are logged);
    - :meth:`state_dict` / :meth:`load_state_dict`: hook state saved in checkpoints (weights_only-safe).
    """

    name: str = ""

    def on_iteration_start(self, ctx: TrainContext) -> None:
        pass

    def on_batch(self, ctx: TrainContext, data: TensorDictBase) -> None:
        pass

    def on_iteration_end(self, ctx: TrainContext, metrics: dict) -> None:
        pass

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass


def _hook_name(hook: TrainHook, i: int) -> str:
    return hook.name or f"{type(hook).__name__}_{i}"


def _check_resume_config(found: dict, cfg: TrainConfig, path: Path) -> None:
    found = with_added_defaults(found, type(cfg))
    current = to_dict(cfg)
    problems = []
    for key in sorted(set(found) | set(current)):
        if key in RESUME_MUTABLE:
            continue
        if found.get(key, "<missing>") != current.get(key, "<missing>"):
            problems.append(f"{key}: checkpoint has {found.get(key, '<missing>')!r}, this run has "
                            f"{current.get(key, '<missing>')!r}")
    if problems:
        raise CheckpointError(f"{path}: cannot resume, the config differs from the checkpoint's:\n  "
                              + "\n  ".join(problems))


def _resume_target(cfg: TrainConfig, ckpt_path: Path, payload: dict) -> tuple[TrainConfig, Path | None]:
    """``(cfg with run_dir set, parent run folder or None)``: where a resumed run writes.

    In place (parent None) if ``ckpt_path`` is its run folder's latest checkpoint; a fork (a new folder)
    with ``fork=true`` or a different ``run_dir``; otherwise a RunFolderError naming ``resume``.
    """
    home = ckpt_path.parent.parent if ckpt_path.parent.name == "checkpoints" else None
    if home is None and not cfg.run_dir:
        raise RunFolderError(f"resume: {ckpt_path} is not in a run folder's checkpoints/: give the run a run_dir")
    in_place = home is not None and not cfg.fork and (not cfg.run_dir or Path(cfg.run_dir).resolve() == home.resolve())
    iteration = int(payload["state"]["counters"]["iteration"])
    if in_place:
        latest = home / "checkpoints" / "latest.pt"
        if latest.is_file() and latest.resolve() != ckpt_path.resolve():
            newest = int(load_checkpoint(latest)["state"]["counters"]["iteration"])
            if newest != iteration:
                raise RunFolderError(
                    f"resume: {ckpt_path} is iteration {iteration} of {home}, whose latest checkpoint is iteration "
                    f"{newest}; continuing here would rewrite iterations {iteration + 1}-{newest}: add fork=true "
                    f"(a new folder {home}-fork-it{iteration}) or give another run_dir")
        return dataclasses.replace(cfg, run_dir=str(home)), None
    run_dir = cfg.run_dir or str(_free_name(Path(f"{home}-fork-it{iteration}")))
    check_run_dir(run_dir)
    return dataclasses.replace(cfg, run_dir=run_dir), home or ckpt_path.parent


def _free_name(path: Path) -> Path:
    k = 0
    while (candidate := path if k == 0 else path.with_name(f"{path.name}-{k}")).exists():
        k += 1
    return candidate


def _start_fork(run_dir: Path, parent: Path, ckpt_path: Path, payload: dict) -> None:
    """Record the fork's parent folder and checkpoint, and copy the parent's logs (if any) up to the checkpoint."""
    counters = payload["state"]["counters"]
    if parent is not None and (parent / "logs").is_dir() and not (run_dir / "logs").exists():
        shutil.copytree(parent / "logs", run_dir / "logs")
        _truncate_csv_logs(run_dir, counters["agent_transitions"])
    (run_dir / "fork.json").write_text(json.dumps({"parent_run": str(parent), "parent_checkpoint": str(ckpt_path),
                                                   "iteration": counters["iteration"],
                                                   "agent_transitions": counters["agent_transitions"]}, indent=1))


def _truncate_csv_logs(run_dir: Path, step: int) -> None:
    """Drop CSV log rows after ``step`` (logged after the checkpoint by a run that was killed)."""
    for csv in (run_dir / "logs").glob("*/scalars/**/*.csv"):
        lines = csv.read_text().splitlines()
        keep = [ln for ln in lines if ln and float(ln.split(",", 1)[0]) <= step]
        if len(keep) != len(lines):
            csv.write_text("".join(f"{ln}\n" for ln in keep))


def _checkpoint_state(ctx: TrainContext, hooks: Sequence[TrainHook]) -> dict:
    return {
        MODEL_STATE_KEY: ctx.ac.operator.state_dict(),
        "optimizer": ctx.optimizer.state_dict(),
        "rng": get_rng_state(),
        "counters": ctx.state.as_dict(),
        "config": to_dict(ctx.cfg),
        "value_norm": ctx.value_norm.state_dict() if ctx.value_norm is not None else {},
        "hooks": {_hook_name(h, i): h.state_dict() for i, h in enumerate(hooks)},
    }


def save_training_checkpoint(ctx: TrainContext, hooks: Sequence[TrainHook], recipe: str, name: str) -> Path:
    """Write ``checkpoints/<name>.pt`` and ``checkpoints/latest.pt`` atomically; returns the first."""
    state = _checkpoint_state(ctx, hooks)
    meta = checkpoint_metadata(ctx.ac, recipe)
    folder = ctx.run_dir / "checkpoints"
    path = save_checkpoint(folder / f"{name}.pt", state, metadata=meta)
    save_checkpoint(folder / "latest.pt", state, metadata=meta)
    return path


def _progress(cfg: TrainConfig, initial: int):
    from tqdm.auto import tqdm

    return tqdm(total=cfg.total_agent_transitions, initial=min(initial, cfg.total_agent_transitions),
                unit="agent-step", unit_scale=True, dynamic_ncols=True, disable=not cfg.progress,
                desc="train")


def _log(logger, metrics: dict, step: int) -> None:
    if logger is None:
        return
    for key, value in metrics.items():
        if isinstance(value, (int, float)) and math.isfinite(value):
            logger.log_scalar(key, float(value), step=step)


def _finished(cfg: TrainConfig, state: TrainState) -> bool:
    return state.agent_transitions >= cfg.total_agent_transitions or (
        cfg.max_iterations > 0 and state.iteration >= cfg.max_iterations)


def train(
    cfg: TrainConfig,
    *,
    recipe: str = RECIPE,
    env_factory: EnvFactory = make_env,
    loss_factory: Callable[[TrainConfig, SUASActorCritic], ClipPPOLoss] = make_loss,
    hooks: Sequence[TrainHook] = (),
    init_model: Callable[[SUASActorCritic], None] | None = None,
) -> dict:
    """Run (or resume) a PPO training run; returns a summary dict (see :func:`run`).

    Args:
        cfg: the validated config (:func:`~torchrl_suas.recipes.config.parse_config`).
        recipe: name used for the run folder, the logger and the checkpoint metadata.
        env_factory: ``env_factory(cfg, num_envs, seed=None) -> EnvBase`` (module-level, picklable for
            multi-process collectors); default :func:`make_env`.
        loss_factory: ``loss_factory(cfg, ac) -> ClipPPOLoss``; default :func:`make_loss`.
        hooks: :class:`TrainHook` objects, called in order.
        init_model: called on the fresh model of a new (not resumed) run, e.g. to copy teacher weights.
    """
    payload, parent = None, None
    if cfg.resume:  # read and check the checkpoint before any work
        ckpt_path = resolve_checkpoint(cfg.resume)
        payload = load_checkpoint(ckpt_path)
        if payload["metadata"].get("recipe") != recipe:
            raise CheckpointError(f"{ckpt_path}: written by recipe {payload['metadata'].get('recipe')!r}, "
                                  f"cannot resume it with {recipe!r}")
        for key in (MODEL_STATE_KEY, "optimizer", "rng", "counters", "config"):
            if key not in payload["state"]:
                raise CheckpointError(f"{ckpt_path}: not a resumable training checkpoint (no {key!r})")
        _check_resume_config(payload["state"]["config"], cfg, ckpt_path)
        cfg, parent = _resume_target(cfg, ckpt_path, payload)
    run_dir = prepare_run(cfg, recipe, continues=payload is not None and parent is None)
    if parent is not None:
        _start_fork(run_dir, parent, ckpt_path, payload)

    main_env = env_factory(cfg, cfg.num_envs // cfg.collector_workers)
    if payload is not None:
        ac = model_from_metadata(payload["metadata"], main_env, device=cfg.device, path=ckpt_path)
        if ac.config != cfg.model_config():
            raise CheckpointError(f"{ckpt_path}: model architecture differs from model.* of this run")
        load_state_dict_checked(ac.operator, payload["state"][MODEL_STATE_KEY], name=MODEL_STATE_KEY, path=ckpt_path)
    else:
        ac = make_model(cfg, main_env)
        if init_model is not None:
            init_model(ac)
    loss = loss_factory(cfg, ac)
    optimizer = make_optimizer(cfg, loss)
    gae = make_advantage(cfg)
    value_norm = make_value_norm(cfg)
    state = TrainState()
    if payload is not None:
        try:
            optimizer.load_state_dict(payload["state"]["optimizer"])
            if value_norm is not None:
                value_norm.load_state_dict(payload["state"]["value_norm"])
        except (ValueError, KeyError, RuntimeError) as err:
            raise CheckpointError(f"{ckpt_path}: optimizer or value-norm state does not match: {err}") from None
        state = TrainState(**payload["state"]["counters"])
        for i, hook in enumerate(hooks):
            hook.load_state_dict(payload["state"].get("hooks", {}).get(_hook_name(hook, i), {}))
        if cfg.logger.backend == "csv":
            _truncate_csv_logs(run_dir, state.agent_transitions)

    if cfg.collector_workers == 1:
        collector = make_collector(cfg, env_factory, collector_policy(ac), env=main_env)
        env = collector.env
    else:
        main_env.close()
        collector = make_collector(cfg, env_factory, collector_policy(ac))
        env = None
    logger = make_logger(cfg.logger, run_dir, recipe)
    ctx = TrainContext(cfg, run_dir, ac, loss, optimizer, collector, env, gae, value_norm, logger, state)
    if payload is not None:
        set_rng_state(payload["state"]["rng"])  # last: nothing above may consume it differently
        if state.steps_into_episode:
            warnings.warn(f"{ckpt_path} was written mid-episode: the resumed run starts a new episode "
                          "(not bit-identical to an uninterrupted run)", stacklevel=2)
            state.steps_into_episode = 0

    horizon = cfg.scenario().horizon
    every = cfg.checkpoint_every or cfg.iterations_per_episode
    bar = _progress(cfg, state.agent_transitions)
    shown: dict[str, float] = {}
    last_path = None
    iterator = iter(collector)
    try:
        while not _finished(cfg, state):
            t0 = time.perf_counter()
            if state.steps_into_episode == 0:
                start_episode(collector, cfg.seed, state.episodes_started)
                state.episodes_started += 1
            for hook in hooks:
                hook.on_iteration_start(ctx)
            data = next(iterator)
            t1 = time.perf_counter()
            for hook in hooks:
                hook.on_batch(ctx, data)
            stats = batch_stats(data)
            decisiveness = policy_statistics(data)
            rows = prepare_batch(data, ac.critic, gae, value_norm=value_norm, normalize=cfg.normalize_advantage)
            entropy_coeff = entropy_coeff_at(cfg.entropy_schedule, cfg.entropy_coeff, state.agent_transitions,
                                             cfg.total_agent_transitions)
            if isinstance(getattr(loss, "entropy_coeff", None), torch.Tensor):
                loss.entropy_coeff.fill_(entropy_coeff)
            losses = ppo_update(cfg, rows, loss, optimizer, groups=ac.parameter_groups())
            collector.update_policy_weights_()
            t2 = time.perf_counter()

            state.iteration += 1
            state.agent_transitions += stats["agent_transitions"]
            state.env_frames += stats["env_frames"]
            state.episodes_completed += stats["episodes"]
            state.steps_into_episode = (state.steps_into_episode + cfg.rollout_steps) % horizon
            state.wall_time += t2 - t0
            metrics = {
                "train/iteration": state.iteration,
                "train/agent_transitions": state.agent_transitions,
                "train/env_frames": state.env_frames,
                "train/episodes_completed": state.episodes_completed,
                "train/reward": stats["reward"],
                "train/nmac_per_1k_agent_steps": stats["nmac_per_1k_agent_steps"],
                "train/active_aircraft": stats["active_aircraft"],
                "time/collect_s": t1 - t0,
                "time/update_s": t2 - t1,
                "time/agent_transitions_per_s": stats["agent_transitions"] / max(t2 - t0, 1e-9),
                "time/wall_s": state.wall_time,
            }
            metrics["loss/entropy_coeff"] = entropy_coeff
            metrics.update({(k if k.startswith("grad/") else f"loss/{k}"): v for k, v in losses.items()})
            metrics.update(decisiveness)
            metrics.update({k: v for k, v in stats.items() if k.startswith("episode/")})
            ctx.metrics = metrics
            for hook in hooks:
                hook.on_iteration_end(ctx, metrics)
            _log(logger, metrics, state.agent_transitions)

            if state.steps_into_episode == 0 and state.iteration - state.last_checkpoint_iteration >= every \
                    and not _finished(cfg, state):
                state.last_checkpoint_iteration = state.iteration
                last_path = save_training_checkpoint(ctx, hooks, recipe, f"iter_{state.iteration:06d}")

            shown.update({"rew": stats["reward"], "nmac/1k": stats["nmac_per_1k_agent_steps"],
                          "l_obj": losses.get("loss_objective", float("nan")),
                          "l_crit": losses.get("loss_critic", float("nan")),
                          "ent": losses.get("entropy", float("nan"))})
            if "episode/nmac_events" in stats:
                shown["nmac/ep"] = stats["episode/nmac_events"]
            bar.set_postfix({k: f"{v:.3g}" for k, v in shown.items()}, refresh=False)
            bar.update(min(state.agent_transitions, cfg.total_agent_transitions) - bar.n)
        state.last_checkpoint_iteration = state.iteration
        last_path = save_training_checkpoint(ctx, hooks, recipe, "final")
    finally:
        bar.close()
        collector.shutdown()
        if logger is not None and hasattr(logger, "experiment") and hasattr(logger.experiment, "finish"):
            logger.experiment.finish()
        finish_run(run_dir, recipe)

    return {
        "run_dir": str(run_dir),
        "checkpoint": str(last_path),
        **state.as_dict(),
        "agent_transitions_per_s": state.agent_transitions / max(state.wall_time, 1e-9),
        "last_metrics": ctx.metrics,
    }


def run(cfg: TrainConfig) -> dict:
    """The ``train`` recipe: nominal PPO (phase 1); returns a summary.

    Summary keys: ``run_dir``, ``checkpoint`` (the final one, ``<run_dir>/checkpoints/final.pt``),
    the :class:`TrainState` counters, ``agent_transitions_per_s`` and ``last_metrics``.
    """
    return train(cfg, recipe=RECIPE)
