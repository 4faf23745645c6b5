"""``RobustClipPPOLoss``: ``ClipPPOLoss`` plus the paper's invariance and teacher-anchor KL terms.

``eq:full_actor_loss`` / ``eq:total_loss``::

    L_total = L_clip + c_V L_V - c_H H(pi_theta) + lambda_inv L_inv + lambda_anchor L_anchor

with (KL directions exactly as written in the paper)

- ``eq:inv_kl``:    ``L_inv    = E_t[ KL( pi_theta(.|S_t)    || pi_theta(.|Xi_t^FO) ) ]``
- ``eq:anchor_kl``: ``L_anchor = E_t[ KL( pi_theta_bar(.|S_t) || pi_theta(.|S_t) ) ]``

where ``S_t`` is the clean observation, ``Xi_t^FO`` the first-order adversarial one (both written by
:class:`~torchrl_suas.transforms.GPSSpoofTransform`) and ``pi_theta_bar`` the frozen teacher actor.
``L_clip`` and the value loss ``L_V`` (``eq:robust_value_loss``) are ``ClipPPOLoss``'s, computed on the
*observed* (possibly corrupted) observation, as in the paper.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase
from tensordict.utils import NestedKey
from torch import distributions as D
from torchrl.objectives import ClipPPOLoss

from torchrl_suas.envs.keys import TEACHER_LOGITS_KEY
from torchrl_suas.transforms.keys import ADV_OBS_KEY, CLEAN_OBS_KEY, CORRUPTED_KEY, OBS_KEY

__all__ = ["RobustClipPPOLoss"]


class RobustClipPPOLoss(ClipPPOLoss):
    """Clipped PPO with the KL invariance (``eq:inv_kl``) and anchor (``eq:anchor_kl``) regularisers.

    Args:
        actor_network: the trained actor ``pi_theta`` (a probabilistic TorchRL actor).
        critic_network: the trained critic ``V_phi``.
        teacher_actor: the frozen teacher ``pi_theta_bar`` (any probabilistic actor reading the same
            observation key; ``None`` only if ``lambda_anchor == 0``). A copy of its weights is held
            as buffers: it is not in ``loss.parameters()``, gets no gradient, moves with ``.to()``.
        lambda_inv, lambda_anchor: the weights of ``eq:full_actor_loss`` (paper: 0.01 each). Stored as
            buffers, so torchrl's schedulers can change them in place like the other coefficients.
        inv_grad_through_clean: let the gradient of ``L_inv`` flow through ``pi_theta(.|S)`` as well
            as ``pi_theta(.|Xi)``. Default ``True``: ``eq:inv_kl`` is a function of theta through both
            arguments, so this is the exact gradient of ``eq:total_loss``; the anchor term is what keeps
            the clean decision near the teacher. ``False`` detaches the clean side (a TRADES/SA-PPO style
            target: only the decision on ``Xi`` is pulled towards the decision on ``S``); that update is
            a semi-gradient, not the gradient of any loss, and is offered for ablations.
        **kwargs: every ``ClipPPOLoss`` argument (``clip_epsilon``, ``entropy_coeff``, ...).

    Keys (``set_keys``): ``observation`` (what the actor reads, the observed ``tilde S``),
    ``observation_clean`` (``S``), ``observation_adv`` (``Xi``) and ``corrupted`` (the per-agent flag),
    defaulting to the keys ``GPSSpoofTransform`` writes, ``teacher_logits`` (optional: the teacher's
    logits at ``S``, written by :meth:`add_teacher_logits`), plus every ``ClipPPOLoss`` key. When the
    default ``observation`` key is not one the actor reads, the actor's single observation-like
    ``in_key`` is taken; an ``observation`` key the actor does not read is refused (the clean and
    adversarial observations would be put where the actor never looks, and ``L_inv`` would be 0).

    Cost: the observed observation is ``Xi`` where ``corrupted`` and ``S`` elsewhere, so the PPO term's
    distribution ``pi(.|tilde S)`` already is one side of ``L_inv`` on every row. For categorical
    actors (and when ``corrupted`` is in the batch) the loss needs the actor on the *other*
    observation of each row only, and runs it in the same call as the PPO term's: one actor pass over
    the minibatch's observed rows followed by their other rows (``2M`` rows), whose first half feeds
    ``L_clip``, the entropy and the critic (through what the actor writes, e.g. a shared embedding)
    and whose second half completes ``L_inv``. The result is that of separate passes on ``S`` and
    ``Xi``, up to float summation order.
    The teacher is frozen, so ``pi_theta_bar(.|S)`` of a row is the same in every epoch:
    :meth:`add_teacher_logits` computes it once per collected batch, and the loss reads it from the
    batch when the ``teacher_logits`` entry is there (and evaluates the teacher otherwise).

    Output: ``ClipPPOLoss``'s entries plus ``loss_inv`` (``lambda_inv * L_inv``), ``loss_anchor``
    (``lambda_anchor * L_anchor``) and the raw masked means ``kl_inv`` and ``kl_anchor``, so the sum of
    the ``loss_*`` entries is ``eq:total_loss``. Every mean honours the loss mask (``loss_mask_key``).

    Examples:
        >>> import torch
        >>> from torch import nn
        >>> from tensordict import TensorDict
        >>> from tensordict.nn import TensorDictModule
        >>> from torchrl.modules import ProbabilisticActor, ValueOperator
        >>> def actor(seed):
        ...     torch.manual_seed(seed)
        ...     net = TensorDictModule(nn.Linear(4, 3), in_keys=["observation"], out_keys=["logits"])
        ...     return ProbabilisticActor(net, in_keys=["logits"], distribution_class=torch.distributions.Categorical,
        ...                               return_log_prob=True)
        >>> policy, teacher = actor(0), actor(1)
        >>> loss = RobustClipPPOLoss(policy, ValueOperator(nn.Linear(4, 1), in_keys=["observation"]), teacher,
        ...                          lambda_inv=0.01, lambda_anchor=0.01)
        >>> loss.set_keys(observation_clean="observation_clean", observation_adv="observation_adv", corrupted="corrupted")
        >>> clean = torch.randn(8, 4)
        >>> adv = clean - 0.05 * torch.randn(8, 4).sign()  # Xi = S - kappa * sign(grad V), as GPSSpoofTransform writes
        >>> corrupted = torch.rand(8, 1) < 0.5
        >>> batch = TensorDict({"observation": torch.where(corrupted, adv, clean), "observation_clean": clean,
        ...                     "observation_adv": adv, "corrupted": corrupted, "action": torch.randint(3, (8,)),
        ...                     "action_log_prob": torch.full((8,), -1.1), "advantage": torch.randn(8, 1),
        ...                     "value_target": torch.randn(8, 1)}, [8])
        >>> out = loss(batch)
        >>> sorted(k for k in out.keys() if k.startswith("loss_"))
        ['loss_anchor', 'loss_critic', 'loss_entropy', 'loss_inv', 'loss_objective']
        >>> total = sum(v for k, v in out.items() if k.startswith("loss_"))  # eq:total_loss
        >>> total.backward()
    """

    @dataclass
    class _AcceptedKeys(ClipPPOLoss._AcceptedKeys):
        observation: NestedKey = OBS_KEY
        observation_clean: NestedKey = CLEAN_OBS_KEY
        observation_adv: NestedKey = ADV_OBS_KEY
        corrupted: NestedKey = CORRUPTED_KEY
        teacher_logits: NestedKey = TEACHER_LOGITS_KEY

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    _schedulable_buffers = ClipPPOLoss._schedulable_buffers | {"lambda_inv", "lambda_anchor"}

    def __init__(self, actor_network, critic_network=None, teacher_actor: TensorDictModuleBase | None = None, *,
                 lambda_inv: float = 0.01, lambda_anchor: float = 0.01, inv_grad_through_clean: bool = True,
                 **kwargs):
        for name, value in (("lambda_inv", lambda_inv), ("lambda_anchor", lambda_anchor)):
            if not (float(value) >= 0.0):
                raise ValueError(f"{name}: must be >= 0 (a weight of eq:full_actor_loss), got {value!r}")
        if teacher_actor is None and float(lambda_anchor) > 0:
            raise ValueError("teacher_actor: required when lambda_anchor > 0 (eq:anchor_kl needs pi_theta_bar)")
        super().__init__(actor_network, critic_network, **kwargs)
        self._follow_actor_observation()
        self.register_buffer("lambda_inv", torch.tensor(float(lambda_inv)))
        self.register_buffer("lambda_anchor", torch.tensor(float(lambda_anchor)))
        self.inv_grad_through_clean = inv_grad_through_clean
        self._init_teacher(teacher_actor)
        self._categorical_actor = self._has_categorical_distribution(actor_network)

    @staticmethod
    def _has_categorical_distribution(actor) -> bool:
        """Whether ``actor``'s distribution class (its last probabilistic module's) is categorical, so
        that one actor pass can serve both observations of a row (see the class doc)."""
        classes = [m.distribution_class for m in actor.modules() if isinstance(getattr(m, "distribution_class", None), type)]
        return bool(classes) and issubclass(classes[-1], (D.Categorical, D.OneHotCategorical))

    def _actor_in_keys(self) -> list:
        return [k if isinstance(k, tuple) else (k,) for k in self.actor_network.in_keys]

    def _follow_actor_observation(self) -> None:
        """Point ``observation`` at what the actor reads (see the class doc), or refuse."""
        key = self.tensor_keys.observation
        in_keys = self._actor_in_keys()
        if (key if isinstance(key, tuple) else (key,)) in in_keys:
            return
        candidates = [k for k in in_keys if "obs" in str(k[-1])]
        if len(candidates) != 1:
            raise ValueError(f"RobustClipPPOLoss: the observation key {key!r} is not among the actor's in_keys "
                             f"{self.actor_network.in_keys}; call loss.set_keys(observation=<the key the actor reads>)")
        super().set_keys(observation=candidates[0] if len(candidates[0]) > 1 else candidates[0][0])

    def set_keys(self, **kwargs) -> None:
        super().set_keys(**kwargs)
        if "observation" in kwargs and hasattr(self, "actor_network"):
            key = kwargs["observation"]
            if (key if isinstance(key, tuple) else (key,)) not in self._actor_in_keys():
                raise ValueError(f"RobustClipPPOLoss: observation={key!r} is not among the actor's in_keys "
                                 f"{self.actor_network.in_keys}: L_inv would compare observations the actor never reads")

    def _batch_entry(self, tensordict: TensorDictBase, key: NestedKey) -> torch.Tensor:
        value = tensordict.get(key, None)
        if value is None:
            raise KeyError(f"RobustClipPPOLoss: {key!r} is not in the batch; GPSSpoofTransform writes it "
                           "(loss.set_keys(observation_clean=..., observation_adv=...) names other keys)")
        return value

    def _init_teacher(self, teacher_actor) -> None:
        """Hold the teacher's weights as buffers and its module as an unregistered meta shell."""
        if teacher_actor is None:
            self.teacher_params = None
            object.__setattr__(self, "_teacher_shell", None)
            return
        params = TensorDict.from_module(teacher_actor).detach().clone()
        # a plain TensorDict attribute is not registered: keep the leaves as named buffers instead
        self._teacher_buffer_names = []
        for i, (key, value) in enumerate(params.items(True, True)):
            name = f"_teacher_{i}"
            self.register_buffer(name, value)
            self._teacher_buffer_names.append((key, name))
        shell = copy.deepcopy(teacher_actor).to("meta")
        object.__setattr__(self, "_teacher_shell", shell)

    def _teacher_params(self) -> TensorDict:
        td = TensorDict({})
        for key, name in self._teacher_buffer_names:
            td.set(key, getattr(self, name))
        return td

    # ------------------------------------------------------------------ distributions
    def _dist_at(self, tensordict: TensorDictBase, obs_key: NestedKey, teacher: bool = False) -> D.Distribution:
        """The actor's (or teacher's) action distribution with the observation read from ``obs_key``."""
        return self._dist_of(tensordict, self._batch_entry(tensordict, obs_key), teacher)

    def _dist_of(self, tensordict: TensorDictBase, obs: torch.Tensor, teacher: bool = False) -> D.Distribution:
        """The actor's (or teacher's) action distribution on observation ``obs`` (the other in keys, e.g.
        the intruder mask, from ``tensordict``)."""
        module = self._teacher_shell if teacher else self.actor_network
        params = self._teacher_params() if teacher else self.actor_network_params
        td = tensordict.select(*module.in_keys, strict=False).clone(False)
        td.set(self.tensor_keys.observation, obs)
        with params.to_module(module):
            return module.get_dist(td)

    def _masked_mean(self, value: torch.Tensor, tensordict: TensorDictBase) -> torch.Tensor:
        return self._reduce_loss(value.unsqueeze(-1), tensordict).squeeze(-1)

    @staticmethod
    def _kl(p: D.Distribution, q: D.Distribution, name: str) -> torch.Tensor:
        try:
            return D.kl_divergence(p, q)
        except NotImplementedError:
            raise TypeError(f"{name}: torch.distributions.kl_divergence is not implemented for "
                            f"{type(p).__name__} || {type(q).__name__}") from None

    def _log_weight(self, tensordict, adv_shape):
        out = super()._log_weight(tensordict, adv_shape)
        self._observed_dist = out[1]  # pi_theta(.|tilde S), reused by kl_terms
        return out

    def _other_observation(self, tensordict: TensorDictBase) -> torch.Tensor | None:
        """Each row's observation that the actor did not observe (``S`` where ``corrupted``, else ``Xi``);
        ``None`` when the batch has no ``corrupted`` flag."""
        keys = self.tensor_keys
        corrupted = tensordict.get(keys.corrupted, None)
        if corrupted is None:
            return None
        clean_obs = self._batch_entry(tensordict, keys.observation_clean)
        adv_obs = self._batch_entry(tensordict, keys.observation_adv)
        key = keys.observation if isinstance(keys.observation, tuple) else (keys.observation,)
        batch = (tensordict.get(key[:-1]) if len(key) > 1 else tensordict).batch_size  # the actor's batch
        flag = corrupted.reshape(*batch, *([1] * (clean_obs.ndim - len(batch))))  # one flag per observation
        return torch.where(flag, clean_obs, adv_obs)

    def _get_cur_log_prob(self, tensordict: TensorDictBase, params=None):
        """``ClipPPOLoss``'s current log-prob, with the actor run once on the observed rows and their
        other observations (see the class doc); a plain pass for the proximal parameters, for
        non-categorical actors or without the ``corrupted`` flag."""
        self._other_dist = None
        other_obs = self._other_observation(tensordict) if params is None and self._categorical_actor else None
        if other_obs is None:
            return super()._get_cur_log_prob(tensordict, params)
        td = tensordict.select(*self.actor_network.in_keys, strict=False)
        pair = torch.cat([td, td.clone(False).set(self.tensor_keys.observation, other_obs)], dim=0)
        with self.actor_network_params.to_module(self.actor_network):
            dist = self.actor_network.get_dist(pair)
        n = td.shape[0]
        for key in pair.keys(True, True):  # what the actor wrote (e.g. the embedding the critic reads)
            if key not in td.keys(True, True):
                tensordict.set(key, pair.get(key)[:n])
        observed, self._other_dist = (type(dist)(logits=logits) for logits in dist.logits.split(n, dim=0))
        action = tensordict.get(self.tensor_keys.action)
        if action.requires_grad:
            raise RuntimeError(f"tensordict stored {self.tensor_keys.action} requires grad.")
        return observed.log_prob(action), observed, False

    def _clean_and_adv_dists(self, tensordict: TensorDictBase, observed: D.Distribution | None):
        """``(pi(.|S), pi(.|Xi))``, reusing ``observed = pi(.|tilde S)`` where possible."""
        keys = self.tensor_keys
        corrupted = tensordict.get(keys.corrupted, None)
        if not isinstance(observed, (D.Categorical, D.OneHotCategorical)) or corrupted is None:
            return self._dist_at(tensordict, keys.observation_clean), self._dist_at(tensordict, keys.observation_adv)
        flag = corrupted.reshape(observed.batch_shape)
        other = getattr(self, "_other_dist", None)
        if other is None:
            other = self._dist_of(tensordict, self._other_observation(tensordict))
        flag_logits = flag[..., None]
        clean = type(observed)(logits=torch.where(flag_logits, other.logits, observed.logits))
        adv = type(observed)(logits=torch.where(flag_logits, observed.logits, other.logits))
        return clean, adv

    def kl_terms(self, tensordict: TensorDictBase, observed: D.Distribution | None = None):
        """Per-sample ``KL(pi(.|S) || pi(.|Xi))`` and ``KL(pi_bar(.|S) || pi(.|S))`` (None: no teacher).

        ``observed``: ``pi_theta(.|tilde S)`` on this batch, if already computed (see the class doc).
        """
        clean, adv = self._clean_and_adv_dists(tensordict, observed)
        clean_target = clean
        if not self.inv_grad_through_clean:
            clean_target = type(clean)(logits=clean.logits.detach()) if hasattr(clean, "logits") else None
            if clean_target is None:
                with torch.no_grad():
                    clean_target = self._dist_at(tensordict, self.tensor_keys.observation_clean)
        kl_inv = self._kl(clean_target, adv, "L_inv")
        kl_anchor = None
        if self._teacher_shell is not None:
            cached = tensordict.get(self.tensor_keys.teacher_logits, None)
            if cached is not None and isinstance(clean, (D.Categorical, D.OneHotCategorical)):
                teacher = type(clean)(logits=cached)
            else:
                with torch.no_grad():
                    teacher = self._dist_at(tensordict, self.tensor_keys.observation_clean, teacher=True)
            kl_anchor = self._kl(teacher, clean, "L_anchor")
        return kl_inv, kl_anchor

    @torch.no_grad()
    def add_teacher_logits(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Write the frozen teacher's logits at ``observation_clean`` into ``tensordict`` (in place)
        under ``teacher_logits``, for :meth:`kl_terms` to read in every epoch; a no-op without a teacher."""
        if self._teacher_shell is not None:
            dist = self._dist_at(tensordict, self.tensor_keys.observation_clean, teacher=True)
            tensordict.set(self.tensor_keys.teacher_logits, dist.logits)
        return tensordict

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        self._observed_dist = self._other_dist = None
        td_out = super().forward(tensordict)
        kl_inv, kl_anchor = self.kl_terms(tensordict, self._observed_dist)
        self._observed_dist = self._other_dist = None
        mean_inv = self._masked_mean(kl_inv, tensordict)
        td_out.set("loss_inv", self.lambda_inv * mean_inv)
        td_out.set("kl_inv", mean_inv.detach())
        if kl_anchor is not None:
            mean_anchor = self._masked_mean(kl_anchor, tensordict)
            td_out.set("loss_anchor", self.lambda_anchor * mean_anchor)
            td_out.set("kl_anchor", mean_anchor.detach())
        return td_out
