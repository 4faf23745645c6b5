"""``GPSSpoofTransform``: R-contaminated GPS observations (Definition 1) as a TorchRL transform.

Given the true observation ``S_{t+1}`` the agent observes (``eq:r_contam``)

    ``tilde S_{t+1} = S_{t+1}`` with probability ``1 - R``, ``Xi_{t+1}`` with probability ``R``,

independently per agent and per step, with ``Xi_{t+1}`` in the box ``Omega(S_{t+1}) = {Xi : |Xi -
S_{t+1}| <= kappa}`` (``eq:uncertainty_set``). The default ``Xi`` is the paper's closed form against
the frozen teacher critic (``eq:nominal_teacher_adv_state``, Theorem 1):

    ``Xi_{t+1} = S_{t+1} - kappa * sign(grad_S V_teacher(S_{t+1}))``;

other attacks come from :mod:`torchrl_suas.transforms.attacks`. The transform is generic (any env
with a tensor observation: ``kappa`` is required, no masks by default);
:func:`~torchrl_suas.transforms.airspace_spoof_transform` builds it with ``AirspaceEnv``'s kappa and masks.
"""

from __future__ import annotations

import copy
from typing import Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey, unravel_key
from torch import nn
from torchrl.data import Bounded, Categorical, Composite, TensorSpec
from torchrl.envs.transforms import Transform

from torchrl_suas.transforms.attacks.base import (
    Attack,
    AttackContext,
    _event_view,
    gather_agents,
    make_attack,
    project,
)
from torchrl_suas.transforms.attacks.gradient import check_grad_available, default_value_key, freeze
from torchrl_suas.transforms.kappa import as_kappa, check_kappa_event
from torchrl_suas.transforms.keys import OBS_KEY, derived_keys, group_of

__all__ = ["GPSSpoofTransform"]

_AUTO = "auto"


def _check_prob(value) -> torch.Tensor:
    """R as a float tensor in [0, 1] (a scalar or one value per env)."""
    try:
        r = torch.as_tensor(value, dtype=torch.float32).detach().clone()
    except (TypeError, ValueError, RuntimeError) as err:
        raise ValueError(f"corruption_prob: expected a number or a tensor, got {value!r} ({err})") from None
    if r.numel() == 0 or not torch.isfinite(r).all() or (r < 0).any() or (r > 1).any():
        raise ValueError(f"corruption_prob: R of eq:r_contam must lie in [0, 1], got {r.tolist()}")
    return r


def _prefix_mask(mask: torch.Tensor, obs_shape: torch.Size, min_dims: int, name: str) -> torch.Tensor:
    """``mask`` (a prefix of ``obs_shape``, at least ``min_dims`` long) viewed to broadcast over ``obs``."""
    if mask.dtype != torch.bool:
        mask = mask.bool()
    if mask.ndim == min_dims + 1 and mask.shape[-1] == 1 and mask.shape[:-1] == obs_shape[:min_dims]:
        mask = mask.squeeze(-1)  # a [*A, 1] agent mask
    if not (min_dims <= mask.ndim <= len(obs_shape) and mask.shape == obs_shape[: mask.ndim]):
        raise ValueError(
            f"{name}: shape {list(mask.shape)} is not a prefix of the observation shape "
            f"{list(obs_shape)} covering the agent dims {list(obs_shape[:min_dims])}"
        )
    return mask.reshape((*mask.shape, *([1] * (len(obs_shape) - mask.ndim))))


class GPSSpoofTransform(Transform):
    """R-contamination of an observation by a bounded GPS attack (Definition 1, ``eq:r_contam``).

    On reset and on every step, for each agent independently (probability ``corruption_prob``),
    the observation at ``observation_key`` is replaced by an adversarial one ``Xi`` in the box
    ``|Xi - S| <= kappa`` (``eq:uncertainty_set``). By default ``Xi`` is the paper's first-order
    closed form against the frozen ``teacher`` critic, ``Xi = S - kappa * sign(grad_S V(S))``
    (``eq:nominal_teacher_adv_state``).

    Written keys (defaults for ``("agents", "observation")``; see :mod:`torchrl_suas.transforms.keys`):

    - ``observation_key``: the observed ``tilde S`` (``Xi`` where corrupted, ``S`` elsewhere);
    - ``clean_key`` = ``("agents", "observation_clean")``: the true ``S``;
    - ``adv_key`` = ``("agents", "observation_adv")``: ``Xi`` for *every* agent (for the robust loss);
    - ``corrupted_key`` = ``("agents", "corrupted")``: bool ``[*B, N, 1]``, True where ``tilde S = Xi``.

    Padded aircraft slots (``agent_mask_key`` False) and absent intruder rows (``entry_mask_key``
    False) get kappa = 0, so they are never perturbed (and padded slots never flagged).

    Args:
        teacher: the frozen critic ``V_teacher`` differentiated by gradient attacks: an ``nn.Module``
            on the observation tensor, or a ``TensorDictModule`` (e.g. a TorchRL critic with in keys
            ``[observation, intruder_mask]``), read at ``value_key``. The transform keeps a frozen
            *copy* (``bar phi``: ``requires_grad_(False)``, eval mode) at ``transform.teacher``, so a
            critic that shares an encoder with a policy being trained is never frozen by accident;
            load new teacher weights with ``transform.teacher.load_state_dict``. ``None`` for
            attacks that need no critic (or that hold their own, e.g. a white-box ``critic=``).
        kappa: the bound of ``eq:uncertainty_set`` in the observation's physical units, broadcastable
            to one agent's observation (required, keyword-only). For ``AirspaceEnv``:
            :func:`~torchrl_suas.transforms.airspace_kappa`, ``[60 m, 60 m, 5 deg, 2 m/s, 60 m, 0]`` per
            feature ``[x, y, psi, v, d_g, u_-]`` (Section IV-A; ``kappa_dg`` is ours and ``u_-`` is not
            GPS-derived, see :mod:`~.kappa`), which :func:`~torchrl_suas.transforms.airspace_spoof_transform`
            passes.
        corruption_prob: R in [0, 1]: a float, or a tensor ``[B]`` with one value per env (so a whole
            evaluation sweep over R is one batched rollout). Settable at any time (curriculum).
        attack: a registry name (``"first_order"``, ``"pgd"``, ...) or an
            :class:`~torchrl_suas.transforms.attacks.Attack`.
        observation_key: the observation (default ``("agents", "observation")``).
        clean_key, adv_key, corrupted_key: output keys (default: derived from ``observation_key``).
        agent_mask_key: active-agent mask ``[*B, N]``, used when present (default None: never). The
            airspace's is :data:`~torchrl_suas.transforms.AGENT_MASK_KEY` (set by ``airspace_spoof_transform``).
        entry_mask_key: real-row mask ``[*B, N, 1+m]``, used when present (default None: never). The
            airspace's is :data:`~torchrl_suas.transforms.INTRUDER_MASK_KEY` (set by ``airspace_spoof_transform``).
        agent_done_key: per-agent done releasing stateful attack state (``"auto"``: the ``"done"``
            entry of the observation's group, when present).
        value_key: out key of a TensorDictModule teacher (default: an out key ending in
            ``"state_value"``, else its last out key).
        seed: seed of the transform's own ``torch.Generator`` (one per device, each seeded with it);
            same seed, same corruption on CPU. Default: drawn from torch's global RNG. Give each
            worker of a multi-process collector its own seed, or their corruption draws coincide.
        generator: use this generator instead (on its device); exclusive with ``seed``.
        event_dims: trailing dims of one agent's observation (default: inferred from the
            tensordict, the observation's dims beyond its group's batch dims).
        check_finite: raise on NaN/inf observations (default True).
        adv_for_all: compute ``Xi`` for every active agent (default, what the robust loss needs) or,
            if False, only for the corrupted ones (cheaper, e.g. for evaluation; ``adv_key`` then
            equals ``S`` for the others).
        compact: run a gradient attack only on the agents that need ``Xi`` (active, or corrupted),
            gathered into one ``[K, *event]`` batch, when some are not needed (padded slots). Valid for
            per-agent models; a TensorDictModule target then sees only the observation group's entries.

    Examples:
        >>> import torch
        >>> from torch import nn
        >>> from torchrl.envs import TransformedEnv
        >>> from torchrl.envs.libs.vmas import VmasEnv
        >>> base = VmasEnv("navigation", num_envs=4, n_agents=2, continuous_actions=False, seed=0)
        >>> obs_dim = base.observation_spec["agents", "observation"].shape[-1]
        >>> critic = nn.Sequential(nn.Linear(obs_dim, 16), nn.Tanh(), nn.Linear(16, 1))  # a teacher's V(S)
        >>> env = TransformedEnv(base, GPSSpoofTransform(critic, kappa=0.05, corruption_prob=0.25, seed=0))
        >>> env.transform.corruption_prob = torch.tensor([0.0, 0.1, 0.3, 0.5])  # per-env sweep
        >>> data = env.rollout(3)["next", "agents"]
        >>> bool((data["observation_adv"] - data["observation_clean"]).abs().amax() <= 0.05 + 1e-4)  # |Xi - S| <= kappa
        True

        On ``AirspaceEnv``, :func:`~torchrl_suas.transforms.airspace_spoof_transform` supplies the
        airspace's kappa and masks:

        >>> from torchrl_suas.envs import AirspaceEnv
        >>> from torchrl_suas.models import make_actor_critic
        >>> from torchrl_suas.transforms import airspace_spoof_transform
        >>> airspace = AirspaceEnv(batch_size=[4], seed=0)
        >>> teacher = make_actor_critic(airspace)  # stands for a trained teacher
        >>> env = TransformedEnv(airspace, airspace_spoof_transform(teacher.critic, corruption_prob=0.25, seed=0))
        >>> env.rollout(3)["next", "agents", "corrupted"].shape[:2]
        torch.Size([4, 3])
    """

    def __init__(
        self,
        teacher: nn.Module | None = None,
        *,
        kappa: float | Sequence[float] | torch.Tensor,
        corruption_prob: float | torch.Tensor = 0.0,
        attack: str | Attack = "first_order",
        observation_key: NestedKey = OBS_KEY,
        clean_key: NestedKey | None = None,
        adv_key: NestedKey | None = None,
        corrupted_key: NestedKey | None = None,
        agent_mask_key: NestedKey | None = None,
        entry_mask_key: NestedKey | None = None,
        agent_done_key: NestedKey | None = _AUTO,
        value_key: NestedKey | None = None,
        seed: int | None = None,
        generator: torch.Generator | None = None,
        event_dims: int | None = None,
        check_finite: bool = True,
        adv_for_all: bool = True,
        compact: bool = True,
    ):
        observation_key = unravel_key(observation_key)
        derived = derived_keys(observation_key)
        self.clean_key, self.adv_key, self.corrupted_key = (
            unravel_key(k if k is not None else d) for k, d in zip((clean_key, adv_key, corrupted_key), derived)
        )
        super().__init__(in_keys=[observation_key],
                         out_keys=[observation_key, self.clean_key, self.adv_key, self.corrupted_key])
        self.observation_key = observation_key
        self.agent_mask_key = None if agent_mask_key is None else unravel_key(agent_mask_key)
        self.entry_mask_key = None if entry_mask_key is None else unravel_key(entry_mask_key)
        self.agent_done_key = self._resolve_done_key(agent_done_key)
        if event_dims is not None and (not isinstance(event_dims, int) or event_dims < 1):
            raise ValueError(f"event_dims: must be an int >= 1, got {event_dims!r}")
        self.event_dims = event_dims
        self.check_finite = bool(check_finite)
        self.adv_for_all, self.compact = bool(adv_for_all), bool(compact)
        if kappa is None:
            raise ValueError("kappa: the bound of eq:uncertainty_set is required (for AirspaceEnv: "
                             "airspace_kappa(), or build the transform with airspace_spoof_transform())")
        self.register_buffer("kappa", as_kappa(kappa), persistent=False)
        self.register_buffer("_corruption_prob", _check_prob(corruption_prob), persistent=False)
        self.teacher, self.value_key = self._init_teacher(teacher, value_key)
        self.attack = make_attack(attack)
        self._init_rng(seed, generator)

    # ------------------------------------------------------------------ construction
    def _resolve_done_key(self, key):
        if key == _AUTO:
            group = group_of(self.observation_key)
            return group + ("done",) if group else None
        return None if key is None else unravel_key(key)

    def _init_teacher(self, teacher, value_key):
        if teacher is None:
            return None, value_key
        if not isinstance(teacher, nn.Module):
            raise TypeError(f"teacher: expected an nn.Module or a TensorDictModule, got {type(teacher).__name__}")
        if isinstance(teacher, TensorDictModuleBase):
            in_keys = [unravel_key(k) for k in teacher.in_keys]
            if self.observation_key not in in_keys:
                raise ValueError(
                    f"teacher: the TensorDictModule reads {in_keys}, not the observation key {self.observation_key!r}"
                )
            value_key = default_value_key(teacher) if value_key is None else unravel_key(value_key)
        return freeze(copy.deepcopy(teacher)), value_key

    def _init_rng(self, seed, generator) -> None:
        if seed is not None and generator is not None:
            raise ValueError("pass either seed= or generator=, not both")
        if generator is not None and not isinstance(generator, torch.Generator):
            raise TypeError(f"generator: expected a torch.Generator, got {type(generator).__name__}")
        if seed is None:
            seed = int(torch.randint(0, 2**62, (), generator=None)) if generator is None else generator.initial_seed()
        self._seed = int(seed)
        self._generators = {} if generator is None else {str(generator.device): generator}

    def set_seed(self, seed: int) -> None:
        """Re-seed the transform's generators (same seed, same corruption sequence on CPU)."""
        self._seed = int(seed)
        for g in self._generators.values():
            g.manual_seed(self._seed)

    def _generator(self, device: torch.device) -> torch.Generator:
        device = torch.device(device)
        if device.type == "cuda" and device.index is None:
            device = torch.device("cuda", torch.cuda.current_device())
        key = str(device)
        gen = self._generators.get(key)
        if gen is None:
            gen = self._generators[key] = torch.Generator(device=device).manual_seed(self._seed)
        return gen

    def train(self, mode: bool = True):
        super().train(mode)
        if self.teacher is not None:
            self.teacher.eval()  # the teacher is frozen
        return self

    # ------------------------------------------------------------------ R
    @property
    def corruption_prob(self) -> torch.Tensor:
        """R of ``eq:r_contam``: a scalar tensor or one value per env ``[B]``; assign to change it."""
        return self._corruption_prob

    @corruption_prob.setter
    def corruption_prob(self, value) -> None:
        r = _check_prob(value).to(self.kappa.device)
        parent = self.parent
        if parent is not None:
            self._check_prob_shape(r, parent.batch_size)
        if r.shape == self._corruption_prob.shape:
            self._corruption_prob.copy_(r)
        else:
            self._corruption_prob = r

    @staticmethod
    def _check_prob_shape(r: torch.Tensor, batch_size: torch.Size) -> None:
        if r.ndim and r.shape != batch_size[: r.ndim]:
            raise ValueError(
                f"corruption_prob: shape {list(r.shape)} must be [] (one R for all) or the env batch "
                f"size {list(batch_size)} (one R per env)"
            )

    def _prob_view(self, batch_size: torch.Size, agent_ndim: int, like: torch.Tensor) -> torch.Tensor:
        r = self._corruption_prob
        self._check_prob_shape(r, batch_size)
        return r.to(like.device, like.dtype).reshape((*r.shape, *([1] * (agent_ndim - r.ndim))))

    # ------------------------------------------------------------------ masks and shapes
    def _event_dims(self, tensordict: TensorDictBase, obs: torch.Tensor) -> int:
        if self.event_dims is not None:
            dims = self.event_dims
        else:
            group = group_of(self.observation_key)
            node = tensordict.get(group) if group else tensordict
            dims = obs.ndim - node.batch_dims
        if not 1 <= dims <= obs.ndim:
            raise ValueError(f"observation {self.observation_key!r}: cannot infer one agent's event dims "
                             f"(got {dims} for shape {list(obs.shape)}); pass event_dims=")
        return dims

    def _kappa_event(self, obs: torch.Tensor, event_dims: int) -> torch.Tensor:
        event_shape = obs.shape[obs.ndim - event_dims:]
        check_kappa_event(self.kappa, event_shape)
        return self.kappa.to(obs.device, obs.dtype).expand(event_shape)

    def _active(self, td: TensorDictBase, obs: torch.Tensor, agent_ndim: int) -> torch.Tensor:
        mask = td.get(self.agent_mask_key, None) if self.agent_mask_key is not None else None
        if mask is None:
            return torch.ones(obs.shape[:agent_ndim], dtype=torch.bool, device=obs.device)
        view = _prefix_mask(mask, obs.shape, agent_ndim, f"agent mask {self.agent_mask_key!r}")
        return view.reshape(obs.shape[:agent_ndim])

    def _entries(self, td: TensorDictBase, obs: torch.Tensor, agent_ndim: int) -> torch.Tensor | None:
        mask = td.get(self.entry_mask_key, None) if self.entry_mask_key is not None else None
        if mask is None:
            return None
        return _prefix_mask(mask, obs.shape, agent_ndim, f"entry mask {self.entry_mask_key!r}")

    # ------------------------------------------------------------------ core
    def _prepare(self, td: TensorDictBase, obs: torch.Tensor | None, update_envs=None):
        """Checks, the masked kappa and the attack context: ``(kappa, active, ctx)``."""
        if obs is None:
            raise KeyError(f"{type(self).__name__}: observation {self.observation_key!r} not found in {td}")
        if not obs.is_floating_point():
            raise TypeError(f"GPSSpoofTransform: observation {self.observation_key!r} must be floating point, "
                            f"got {obs.dtype}")
        if self.attack.needs_grad:
            check_grad_available(f"GPSSpoofTransform(attack={self.attack.name!r})")
        if self.check_finite and not torch.isfinite(obs).all():
            raise ValueError(f"GPSSpoofTransform: observation {self.observation_key!r} contains NaN or inf")
        event_dims = self._event_dims(td, obs)
        agent_ndim = obs.ndim - event_dims
        kappa_event = self._kappa_event(obs, event_dims)
        active = self._active(td, obs, agent_ndim)
        keep = _event_view(active, event_dims)
        entries = self._entries(td, obs, agent_ndim)
        if entries is not None:
            keep = keep & entries
        kappa = torch.where(keep, kappa_event, torch.zeros((), dtype=obs.dtype, device=obs.device))
        ctx = AttackContext(
            generator=self._generator(obs.device), event_dims=event_dims, env_dims=td.batch_dims,
            critic=self.teacher, value_key=self.value_key, tensordict=td, obs_key=self.observation_key,
            agent_mask=active, kappa_event=kappa_event, update_envs=update_envs,
        )
        return kappa, active, ctx

    def _spoof(self, td: TensorDictBase, source: torch.Tensor | None = None,
               update_envs: torch.Tensor | None = None) -> TensorDictBase:
        """``eq:r_contam``: write the observed, clean and adversarial observations and the flag into ``td``."""
        obs = td.get(self.observation_key, None) if source is None else source
        if obs is None and self.missing_tolerance:
            return td
        kappa, active, ctx = self._prepare(td, obs, update_envs)
        prob = self._prob_view(td.batch_size, active.ndim, obs)
        corrupted = self.attack.corruption(prob, obs, kappa, ctx) & active
        xi = self._attack(td, obs, kappa, ctx, active if self.adv_for_all else corrupted)
        observed = torch.where(_event_view(corrupted, ctx.event_dims), xi, obs)
        td.set(self.clean_key, obs.detach().clone())
        td.set(self.adv_key, xi)
        td.set(self.observation_key, observed)
        td.set(self.corrupted_key, corrupted.unsqueeze(-1))
        return td

    def adversarial_observation(self, tensordict: TensorDictBase) -> torch.Tensor:
        """``Xi`` for every active agent of stored data, e.g. a whole collected batch at loss time.

        Computed from the clean key when present (else the observation key) in one batched call;
        no corruption is drawn (an attack's own draws, e.g. PGD's random start, come from the
        transform's generator) and ``tensordict`` is not modified. Stateless attacks only. With
        ``adv_for_all=False`` in the env, this is the cheap way to get ``Xi`` for the robust loss.
        """
        if self.attack.stateful:
            raise RuntimeError(f"attack {self.attack.name!r} is stateful: use it inside an env, not on stored data")
        obs = tensordict.get(self.clean_key, None)
        obs = tensordict.get(self.observation_key, None) if obs is None else obs
        kappa, active, ctx = self._prepare(tensordict, obs)
        return self._attack(tensordict, obs, kappa, ctx, active)

    def _attack(self, td, obs, kappa, ctx: AttackContext, need: torch.Tensor) -> torch.Tensor:
        """``Xi`` (projected, detached) where ``need``, ``S`` elsewhere; compacted when possible."""
        everyone = bool(need.all())
        sub = None
        if not everyone and self.compact and self.attack.needs_grad and not self.attack.stateful and need.ndim >= 1:
            group = group_of(self.observation_key)  # the excluded keys are named inside the group
            exclude = [key[-1] if group else key for key in (self.clean_key, self.adv_key)]
            sub = gather_agents(ctx, need, exclude=exclude)
        if sub is None:
            xi = project(self.attack(obs, kappa, ctx), obs, kappa).detach()
            return xi if everyone else torch.where(_event_view(need, ctx.event_dims), xi, obs)
        xi = obs.detach().clone()
        if bool(need.any()):
            obs_c, kappa_c = obs[need], kappa[need]
            xi[need] = project(self.attack(obs_c, kappa_c, sub), obs_c, kappa_c).detach()
        return xi

    def _release_done(self, td: TensorDictBase) -> None:
        if not self.attack.stateful or self.agent_done_key is None:
            return
        done = td.get(self.agent_done_key, None)
        flag = td.get(self.corrupted_key)
        if done is not None and done.shape == flag.shape:
            self.attack.release(done.squeeze(-1))

    @staticmethod
    def _env_reset_mask(tensordict: TensorDictBase | None, batch_size: torch.Size) -> torch.Tensor | None:
        reset = tensordict.get("_reset", None) if tensordict is not None else None
        if reset is None:
            return None
        return reset.reshape(*batch_size, -1).any(-1)

    # ------------------------------------------------------------------ Transform API
    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        """On ``env.step``: contaminate ``("next", observation)``."""
        next_tensordict = self._spoof(next_tensordict)
        self._release_done(next_tensordict)
        return next_tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        """On ``env.reset``: new attack episode in the reset envs, then contaminate the reset observation."""
        reset = self._env_reset_mask(tensordict, tensordict_reset.batch_size)
        if self.attack.stateful:
            self.attack.reset_state(reset)
        return self._spoof(tensordict_reset, update_envs=reset)

    def _reset_on_native_autoreset(self, tensordict, tensordict_reset):
        return self._reset(tensordict, tensordict_reset)

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Contaminate stored data (e.g. in a replay buffer), from the clean key when present.

        Only stateless attacks: a persistent attack's state belongs to a running env.
        """
        if self.attack.stateful:
            raise RuntimeError(f"attack {self.attack.name!r} is stateful: use it inside an env, not on stored data")
        return self._spoof(tensordict, source=tensordict.get(self.clean_key, None))

    # ------------------------------------------------------------------ specs
    def transform_observation_spec(self, observation_spec: Composite) -> Composite:
        """Declare the clean, adversarial and flag entries; widen a bounded observation by kappa."""
        obs_spec = observation_spec[self.observation_key]
        group = group_of(self.observation_key)
        group_shape = (observation_spec[group] if group else observation_spec).shape
        event_dims = self.event_dims if self.event_dims is not None else len(obs_spec.shape) - len(group_shape)
        if event_dims < 1:
            raise ValueError(f"observation {self.observation_key!r}: no event dims in spec shape "
                             f"{list(obs_spec.shape)}")
        agent_shape = obs_spec.shape[: len(obs_spec.shape) - event_dims]
        check_kappa_event(self.kappa, obs_spec.shape[len(agent_shape):])
        self._check_prob_shape(self._corruption_prob, observation_spec.shape)
        widened = self._widen(obs_spec)
        observation_spec[self.clean_key] = obs_spec.clone()
        observation_spec[self.observation_key] = widened
        observation_spec[self.adv_key] = widened.clone()
        observation_spec[self.corrupted_key] = Categorical(
            2, shape=(*agent_shape, 1), dtype=torch.bool, device=obs_spec.device
        )
        return observation_spec

    def _widen(self, spec: TensorSpec) -> TensorSpec:
        """A bounded spec ``[low, high]`` becomes ``[low - kappa, high + kappa]`` (Xi may leave it)."""
        if not isinstance(spec, Bounded):
            return spec.clone()
        k = self.kappa.to(spec.device, spec.dtype).expand(spec.shape)
        return Bounded(low=spec.space.low - k, high=spec.space.high + k, shape=spec.shape,
                       dtype=spec.dtype, device=spec.device)

    def __repr__(self) -> str:
        r = self._corruption_prob
        r_str = f"{r.item():.3g}" if r.ndim == 0 else f"tensor{list(r.shape)}"
        return (f"{type(self).__name__}(attack={self.attack.name!r}, corruption_prob={r_str}, "
                f"kappa={[round(v, 4) for v in self.kappa.flatten().tolist()]}, key={self.observation_key})")
