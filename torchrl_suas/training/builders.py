"""The parts a training run is composed of, built from its config (phase 1 and phase 2).

Each ``make_*`` returns one TorchRL part configured as the paper says: the env, the Fig. 2 model,
``ClipPPOLoss`` (or :class:`~torchrl_suas.losses.RobustClipPPOLoss`) with the multi-agent keys,
GAE, the value normaliser, Adam and the collector. Episodes are seeded by :func:`episode_seed`.
"""

from __future__ import annotations

import functools
from typing import Callable, Sequence

import numpy as np
import torch
from tensordict.nn import TensorDictSequential
from torchrl.collectors import Collector, MultiSyncCollector
from torchrl.envs import EnvBase, TransformedEnv
from torchrl.envs.utils import ExplorationType
from torchrl.modules import PopArtValueNorm, ValueNorm
from torchrl.objectives import ClipPPOLoss, ValueEstimators
from torchrl.objectives.value import GAE

from torchrl_suas.envs import AirspaceEnv
from torchrl_suas.evaluation.suite import AttackSpec
from torchrl_suas.envs.keys import (
    ACTION_KEY,
    ADVANTAGE_KEY,
    DONE_KEY,
    LOG_PROB_KEY,
    LOGITS_KEY,
    MASK_KEY,
    REWARD_KEY,
    TERMINATED_KEY,
    VALUE_KEY,
    VALUE_TARGET_KEY,
)
from torchrl_suas.losses import RobustClipPPOLoss
from torchrl_suas.models import SUASActorCritic, make_actor_critic
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.training.config import AdversaryConfig, RobustConfig, TrainConfig
from torchrl_suas.transforms import MixedAttack, VictimTransform, airspace_spoof_transform
from torchrl_suas.transforms.attacks import Attack
from torchrl_suas.transforms.attacks.gradient import freeze

__all__ = [
    "EnvFactory",
    "make_env",
    "make_model",
    "make_loss",
    "make_advantage",
    "make_value_norm",
    "make_optimizer",
    "collector_policy",
    "make_collector",
    "episode_seed",
    "start_episode",
    "load_teacher",
    "training_attack",
    "make_robust_env",
    "make_robust_loss",
    "make_adversary_env",
]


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

    The loss's critic is the value head alone (``ActorValueOperator.get_value_head()``): it reads the
    embedding that the actor pass of ``ClipPPOLoss.forward`` wrote into the same tensordict, so one
    encoder pass feeds both heads (Section III-B) and the value loss's gradient reaches the shared
    encoder through that embedding. With ``model.shared_encoder=false`` the value head holds its own
    encoder and reads the observation.
    """
    loss = loss_cls(ac.policy, ac.operator.get_value_head(), clip_epsilon=cfg.clip_epsilon,
                    entropy_coeff=cfg.entropy_coeff, critic_coeff=cfg.critic_coeff, loss_critic_type=cfg.loss_critic_type,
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
    """Adam(lr) over the loss's parameters; the fused kernel on CPU and CUDA (one call per step for
    every parameter, about 4x cheaper than the per-tensor loop on CPU; the same update)."""
    fused = torch.device(cfg.device).type in ("cpu", "cuda") or None
    return torch.optim.Adam(loss.parameters(), lr=cfg.lr, fused=fused)


def collector_policy(ac: SUASActorCritic) -> TensorDictSequential:
    """The actor as run by the collector: writes action, log-prob and logits (not the embedding)."""
    return TensorDictSequential(ac.policy, selected_out_keys=[ACTION_KEY, LOG_PROB_KEY, LOGITS_KEY])


EnvFactory = Callable[..., EnvBase]


def make_collector(cfg: TrainConfig, env_factory: EnvFactory, policy, env: EnvBase | None = None):
    """A ``Collector`` (``collector_workers == 1``, over ``env`` if given) or a ``MultiSyncCollector``.

    Endless (``total_frames=-1``): :func:`train` stops on its own budget. Batches are
    ``[num_envs, rollout_steps]`` with the last dim named ``"time"``. ``collector.backend=ray``:
    TorchRL's Ray collector (:func:`~torchrl_suas.training.ray_collector.make_ray_collector`; the
    actors build their own envs, so ``env`` is not used and the collector's ``env`` is ``None``).
    """
    if cfg.collector.backend == "ray":
        from torchrl_suas.training.ray_collector import make_ray_collector  # imports Ray

        return make_ray_collector(cfg, env_factory, policy)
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


def load_teacher(cfg: RobustConfig, env: EnvBase) -> SUASActorCritic:
    """The frozen phase-1 actor-critic ``(pi_theta_bar, V_phi_bar)`` of ``cfg.teacher``, for ``env``."""
    return load_actor_critic(cfg.teacher_path(), env, device=cfg.device)


def training_attack(specs: Sequence[AttackSpec], teacher: SUASActorCritic, learner: SUASActorCritic | None = None,
                    *, compact: bool = False) -> Attack:
    """The phase-2 adversary: the attack of the one entry of ``specs``, or a
    :class:`~torchrl_suas.transforms.MixedAttack` of all of them (``attack=mixed``; ``compact`` is
    its ``compact``, the config's ``attack_mix_compact``).

    Each entry is built by :meth:`AttackSpec.build <torchrl_suas.evaluation.AttackSpec.build>`, as the
    evaluation suite builds it: ``teacher`` entries on the frozen teacher, white-box entries on
    ``learner`` (:mod:`~torchrl_suas.training.adversary`). Without a ``learner`` (the env's first
    reset, before any collection) a white-box entry stands in on the teacher's network.
    """
    def build(spec: AttackSpec) -> Attack:
        if spec.white_box and learner is None:
            spec = AttackSpec(spec.name, "teacher")
        return spec.build(model=learner, teacher=teacher)[1]

    attacks = [build(spec) for spec in specs]
    return attacks[0] if len(attacks) == 1 else MixedAttack(attacks, compact=compact)


def make_robust_env(cfg: RobustConfig, num_envs: int | None = None, seed: int | None = None):
    """``AirspaceEnv`` + ``GPSSpoofTransform`` driven by the frozen teacher (critic, or actor for
    ``attack=policy_kl``) with the adversary of :func:`training_attack`."""
    base = make_env(cfg, num_envs, seed)
    teacher = load_teacher(cfg, base)
    attack = training_attack(cfg.adversary(), teacher, compact=cfg.attack_mix_compact)
    spoof = airspace_spoof_transform(teacher.critic, kappa=cfg.training_kappa(),
                                     corruption_prob=0.0, attack=attack, seed=cfg.seed if seed is None else seed)
    return TransformedEnv(base, spoof)


def make_robust_loss(cfg: RobustConfig, ac: SUASActorCritic, teacher_policy) -> RobustClipPPOLoss:
    """:class:`~torchrl_suas.losses.RobustClipPPOLoss` (``eq:total_loss``) anchored on the frozen teacher actor."""
    return make_loss(cfg, ac, RobustClipPPOLoss, teacher_actor=teacher_policy, lambda_inv=cfg.lambda_inv,
                     lambda_anchor=cfg.lambda_anchor, inv_grad_through_clean=cfg.inv_grad_through_clean)


def make_adversary_env(cfg: AdversaryConfig, num_envs: int | None = None, seed: int | None = None):
    """``AirspaceEnv`` + :class:`~torchrl_suas.transforms.VictimTransform` around the frozen ``cfg.victim``:
    the learned adversary's MDP (its actions are target actions, its reward minus the separation penalty)."""
    base = make_env(cfg, num_envs, seed)
    victim = load_actor_critic(cfg.victim_path(), base, device=cfg.device)
    freeze(victim.operator)
    return TransformedEnv(base, VictimTransform(victim.policy, base.config, corruption_prob=cfg.corruption_prob,
                                                victim_mode=cfg.victim_mode, kappa_dg=cfg.kappa_dg,
                                                steps=cfg.attack_steps, seed=cfg.seed if seed is None else seed))
