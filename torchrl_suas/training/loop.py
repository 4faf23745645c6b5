"""The PPO training loop of both phases, and its extension points (:class:`TrainHook`).

:func:`train` runs (or resumes) a run: collect with a TorchRL ``Collector``, masked multi-agent GAE
(:mod:`~torchrl_suas.training.advantage`), ``epochs`` passes of minibatch steps of a
``ClipPPOLoss`` over a ``TensorDictReplayBuffer`` (:func:`ppo_update`), logging, checkpoints and
resume (:mod:`~torchrl_suas.training.resume`). The recipes compose it: ``train`` (phase 1) with the
defaults, ``robust`` (phase 2) with the spoofed env, the robust loss and the curriculum hook.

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
resolved config. Resuming from a periodic checkpoint therefore reproduces the uninterrupted run bit for bit on CPU (single-process
collector; with ``collector_workers > 1`` action sampling happens in worker processes whose RNGs are
not checkpointed). A resume from a mid-episode (final) checkpoint starts a new episode.

Reuse (phase 2, :mod:`torchrl_suas.training.phases`). :func:`train` takes an ``env_factory`` (e.g.
appending a GPSSpoofTransform), a ``loss_factory`` (e.g.
:func:`~torchrl_suas.training.builders.make_robust_loss`) and :class:`TrainHook` objects (e.g. the
curriculum setting ``corruption_prob`` in :meth:`TrainHook.on_iteration_start`); the loop,
checkpoints, resume, logging and progress bar are shared.
"""

from __future__ import annotations

import dataclasses
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

import torch
from tensordict import TensorDictBase
from torchrl.data import TensorDictReplayBuffer
from torchrl.data.replay_buffers.samplers import SamplerWithoutReplacement
from torchrl.data.replay_buffers.storages import TensorStorage
from torchrl.envs import EnvBase
from torchrl.modules import ValueNorm
from torchrl.objectives import ClipPPOLoss
from torchrl.objectives.value import GAE
from tqdm.auto import tqdm

from torchrl_suas.envs.keys import MASK_KEY, REWARD_KEY
from torchrl_suas.io.checkpoint import CheckpointError, load_state_dict_checked, set_rng_state
from torchrl_suas.losses import RobustClipPPOLoss
from torchrl_suas.models import SUASActorCritic
from torchrl_suas.models.loading import MODEL_STATE_KEY, model_from_metadata
from torchrl_suas.runs.session import finish_run, make_logger, prepare_run
from torchrl_suas.training.advantage import prepare_batch
from torchrl_suas.training.builders import (
    EnvFactory,
    collector_policy,
    make_advantage,
    make_collector,
    make_env,
    make_loss,
    make_model,
    make_optimizer,
    make_value_norm,
    start_episode,
)
from torchrl_suas.training.config import TrainConfig
from torchrl_suas.training.diagnostics import policy_statistics, term_gradient_norms
from torchrl_suas.training.resume import hook_name, load_resume, save_training_checkpoint, start_fork, truncate_csv_logs
from torchrl_suas.training.schedules import scheduled_value

__all__ = ["TrainState", "TrainContext", "TrainHook", "train", "ppo_update", "batch_stats"]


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
    cpu_time: float = 0.0  # process CPU time of the iterations (``time.process_time``)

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
    """A callback of :func:`train`: subclass it and override the hooks you need (all are no-ops).

    One iteration of :func:`train` calls, in this order:

    1. (at an episode boundary: the collector's envs are reseeded and reset)
    2. :meth:`on_iteration_start` ``(ctx)``: before collecting; e.g. set this iteration's
       ``corruption_prob`` on ``ctx.env.transform`` (:class:`~torchrl_suas.training.curriculum.CurriculumHook`);
    3. the collector gathers ``num_envs x rollout_steps`` steps;
    4. :meth:`on_batch` ``(ctx, data)``: the raw ``[B, T]`` batch, before GAE; may change it in place;
    5. GAE, the active-row drop (phase 2: the frozen teacher's logits, once per batch,
       :meth:`~torchrl_suas.losses.RobustClipPPOLoss.add_teacher_logits`) and ``epochs`` of PPO
       minibatch steps;
    6. :meth:`on_iteration_end` ``(ctx, metrics)``: after the update; entries added to ``metrics``
       are logged with the loop's own (at ``step = agent_transitions``);
    7. (at a checkpoint: :meth:`state_dict` is saved under the hook's :attr:`name`).

    On resume, :meth:`load_state_dict` receives what :meth:`state_dict` returned (``{}`` if the
    checkpoint holds nothing for the hook). A hook whose behaviour must survive a resume bit for bit
    is either a function of ``ctx.state`` (as the curriculum is) or saves its state here; the state
    must be ``weights_only``-loadable (tensors, numbers, strings, lists, dicts).

    Attributes:
        name: the key of the hook's state in checkpoints (default ``<ClassName>_<position>``).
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


def _progress(cfg: TrainConfig, initial: int):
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
    recipe: str = "train",
    env_factory: EnvFactory = make_env,
    loss_factory: Callable[[TrainConfig, SUASActorCritic], ClipPPOLoss] = make_loss,
    hooks: Sequence[TrainHook] = (),
    init_model: Callable[[SUASActorCritic], None] | None = None,
) -> dict:
    """Run (or resume) a PPO training run; returns a summary dict (see :func:`run`).

    Args:
        cfg: the validated config (:func:`~torchrl_suas.runs.config.parse_config`).
        recipe: name used for the run folder, the logger and the checkpoint metadata.
        env_factory: ``env_factory(cfg, num_envs, seed=None) -> EnvBase`` (module-level, picklable for
            multi-process collectors); default :func:`make_env`.
        loss_factory: ``loss_factory(cfg, ac) -> ClipPPOLoss``; default :func:`make_loss`.
        hooks: :class:`TrainHook` objects, called in order.
        init_model: called on the fresh model of a new (not resumed) run, e.g. to copy teacher weights.
    """
    payload, parent, ckpt_path = None, None, None
    if cfg.resume:  # read and check the checkpoint before any work
        cfg, payload, ckpt_path, parent = load_resume(cfg, recipe)
    run_dir = prepare_run(cfg, recipe, continues=payload is not None and parent is None)
    if parent is not None:
        start_fork(run_dir, parent, ckpt_path, payload)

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
            hook.load_state_dict(payload["state"].get("hooks", {}).get(hook_name(hook, i), {}))
        if cfg.logger.backend == "csv":
            truncate_csv_logs(run_dir, state.agent_transitions)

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
            t0, cpu0 = time.perf_counter(), time.process_time()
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
            if isinstance(loss, RobustClipPPOLoss):
                loss.add_teacher_logits(rows)
            entropy_coeff = scheduled_value(cfg.entropy_schedule, cfg.entropy_coeff, state.agent_transitions,
                                            cfg.total_agent_transitions)
            if isinstance(getattr(loss, "entropy_coeff", None), torch.Tensor):
                loss.entropy_coeff.fill_(entropy_coeff)
            lr = scheduled_value(cfg.lr_schedule, cfg.lr, state.agent_transitions, cfg.total_agent_transitions)
            for group in optimizer.param_groups:
                group["lr"] = lr
            losses = ppo_update(cfg, rows, loss, optimizer, groups=ac.parameter_groups())
            collector.update_policy_weights_()
            t2 = time.perf_counter()

            state.iteration += 1
            state.agent_transitions += stats["agent_transitions"]
            state.env_frames += stats["env_frames"]
            state.episodes_completed += stats["episodes"]
            state.steps_into_episode = (state.steps_into_episode + cfg.rollout_steps) % horizon
            state.wall_time += t2 - t0
            state.cpu_time += time.process_time() - cpu0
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
                "time/cpu_s": state.cpu_time,
            }
            metrics["loss/entropy_coeff"] = entropy_coeff
            metrics["loss/lr"] = lr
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
