"""GPSSpoofTransform: eq:r_contam inside TorchRL envs (synthetic airspace, AirspaceEnv, VMAS, Gym)."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.collectors import Collector
from torchrl.data import Categorical, Composite, Unbounded
from torchrl.envs import EnvBase, TransformedEnv
from torchrl.envs.utils import check_env_specs

from torchrl_suas.envs import AirspaceEnv, ScenarioConfig
from torchrl_suas.models import make_actor_critic
from torchrl_suas.transforms import (
    ADV_OBS_KEY,
    CLEAN_OBS_KEY,
    CORRUPTED_KEY,
    OBS_KEY,
    DragOffAttack,
    GPSSpoofTransform,
    airspace_kappa,
    airspace_spoof_transform,
    make_attack,
)

IMASK, MASK = ("agents", "intruder_mask"), ("agents", "mask")
EPS32 = torch.finfo(torch.float32).eps


# --------------------------------------------------------------------------- a tiny airspace-shaped env
class TinyAirspace(EnvBase):
    """Same keys and shapes as AirspaceEnv: obs [B, N, 1+m, 6], masks, Categorical(3) actions.

    The last slot is padding; intruder row r of agent i is absent when (i + r) % 3 == 0. The state is
    a random walk that does not depend on the observation, so a fixed action sequence gives the same
    true observations with or without the transform.
    """

    batch_locked = True

    def __init__(self, b: int = 3, n: int = 4, m: int = 2, seed: int = 0, horizon: int | None = None):
        super().__init__(device="cpu", batch_size=torch.Size([b]))
        self.n, self.m, self.horizon = n, m, horizon
        self.rng = torch.Generator().manual_seed(seed)
        agents = Composite(
            observation=Unbounded(shape=(b, n, 1 + m, 6)),
            intruder_mask=Categorical(2, shape=(b, n, 1 + m), dtype=torch.bool),
            mask=Categorical(2, shape=(b, n), dtype=torch.bool),
            shape=(b, n),
        )
        self.full_observation_spec = Composite(agents=agents, shape=(b,))
        self.full_action_spec = Composite(
            agents=Composite(action=Categorical(3, shape=(b, n)), shape=(b, n)), shape=(b,))
        self.full_reward_spec = Composite(agents=Composite(reward=Unbounded(shape=(b, n, 1)), shape=(b, n)),
                                          shape=(b,))
        self.full_done_spec = Composite(
            done=Categorical(2, shape=(b, 1), dtype=torch.bool),
            terminated=Categorical(2, shape=(b, 1), dtype=torch.bool),
            truncated=Categorical(2, shape=(b, 1), dtype=torch.bool),
            shape=(b,),
        )
        rows = torch.arange(1 + m)
        slots = torch.arange(n)
        self.imask = ((slots[:, None] + rows[None]) % 3 != 0) | (rows[None] == 0)
        self.amask = slots < n - 1
        self.imask = (self.imask & self.amask[:, None]).expand(b, n, 1 + m).clone()
        self.amask = self.amask.expand(b, n).clone()
        self.state = torch.zeros(b, n, 1 + m, 6)
        self.t = torch.zeros(b, dtype=torch.long)

    def _obs(self):
        obs = self.state * self.imask[..., None]
        agents = TensorDict({"observation": obs.clone(), "intruder_mask": self.imask.clone(),
                             "mask": self.amask.clone()}, batch_size=self.state.shape[:2])
        return agents

    def _reset(self, tensordict=None, **kwargs):
        reset = tensordict.get("_reset", None) if tensordict is not None else None
        reset = torch.ones(self.batch_size, dtype=torch.bool) if reset is None else reset.reshape(-1)
        scale = torch.tensor([1000.0, 1000.0, math.pi, 20.0, 3000.0, 2.57])
        fresh = (torch.rand(self.state.shape, generator=self.rng) * 2 - 1) * scale
        self.state = torch.where(reset[:, None, None, None], fresh, self.state)
        self.t = torch.where(reset, 0, self.t)
        done = torch.zeros(*self.batch_size, 1, dtype=torch.bool)
        return TensorDict({"agents": self._obs(), "done": done, "terminated": done.clone(),
                           "truncated": done.clone()}, batch_size=self.batch_size)

    def _step(self, tensordict):
        action = tensordict.get(("agents", "action")).float() - 1.0
        noise = torch.randn(self.state.shape, generator=self.rng)
        self.state = self.state + noise * 5.0
        self.state[..., 0, 3] += 2.57 * action
        self.t = self.t + 1
        agents = self._obs()
        agents.set("reward", torch.zeros(*self.state.shape[:2], 1))
        trunc = (self.t >= self.horizon if self.horizon else torch.zeros_like(self.t, dtype=torch.bool))[:, None]
        return TensorDict({"agents": agents, "done": trunc.clone(), "terminated": torch.zeros_like(trunc),
                           "truncated": trunc}, batch_size=self.batch_size)

    def _set_seed(self, seed):
        self.rng.manual_seed(seed or 0)


class Critic(nn.Module):
    """Smooth per-agent critic over one [1+m, 6] observation (physical units)."""

    def __init__(self, m: int = 2):
        super().__init__()
        self.net = nn.Sequential(nn.Linear((1 + m) * 6, 16), nn.Tanh(), nn.Linear(16, 1))

    def forward(self, obs, mask=None):
        if mask is not None:
            obs = obs * mask[..., None]
        return self.net(obs.flatten(-2) / 1000.0)


def td_critic(m: int = 2) -> TensorDictModule:
    return TensorDictModule(Critic(m), in_keys=[OBS_KEY, IMASK], out_keys=[("agents", "state_value")])


def spoofed(b=3, n=4, m=2, env_seed=0, prob=0.5, horizon=None, **kwargs):
    """TinyAirspace + GPSSpoofTransform; ``kwargs`` go to the transform (its ``seed`` defaults to 0)."""
    kwargs.setdefault("seed", 0)
    teacher = kwargs.pop("teacher", td_critic(m))
    base = TinyAirspace(b, n, m, seed=env_seed, horizon=horizon)
    return TransformedEnv(base, airspace_spoof_transform(teacher, corruption_prob=prob, **kwargs))


def fixed_policy(td):
    b, n = td.batch_size[0], td["agents"].batch_size[1]
    td.set(("agents", "action"), (torch.arange(b * n).reshape(b, n) % 3))
    return td


def within_box(data, kappa_event) -> bool:
    clean, keep = data[CLEAN_OBS_KEY], data[IMASK][..., None] & data[MASK][..., None, None]
    bound = torch.where(keep, kappa_event, 0.0)
    tol = 4 * EPS32 * (clean.abs() + bound)
    ok = all(((data[k] - clean).abs() <= bound + tol).all() for k in (OBS_KEY, ADV_OBS_KEY))
    untouched = all(torch.equal(data[k][~keep.expand_as(clean)], clean[~keep.expand_as(clean)])
                    for k in (OBS_KEY, ADV_OBS_KEY))
    return bool(ok and untouched)


# --------------------------------------------------------------------------- specs, keys, masks
def test_check_env_specs_and_keys():
    env = spoofed()
    check_env_specs(env)
    spec = env.observation_spec
    assert spec[CORRUPTED_KEY].shape == (3, 4, 1) and spec[CORRUPTED_KEY].dtype == torch.bool
    assert spec[ADV_OBS_KEY].shape == spec[CLEAN_OBS_KEY].shape == (3, 4, 3, 6)
    assert CLEAN_OBS_KEY == ("agents", "observation_clean") and ADV_OBS_KEY == ("agents", "observation_adv")
    data = env.rollout(4, policy=fixed_policy)
    for d in (data, data["next"]):
        assert within_box(d, airspace_kappa())
        assert d[CORRUPTED_KEY].shape == (3, 4, 4, 1)
        assert not d[CORRUPTED_KEY][..., -1, :].any()  # padded slot never corrupted


def test_adversarial_observation_is_the_first_order_closed_form_for_every_agent():
    """Xi = S - kappa * sign(grad V_teacher(S)) (eq:nominal_teacher_adv_state) for all agents, at R = 0 too."""
    env = spoofed(prob=0.0)
    teacher = env.transform.teacher
    data = env.rollout(2, policy=fixed_policy)["next"]
    s = data[CLEAN_OBS_KEY].clone().requires_grad_(True)
    with torch.enable_grad():
        (grad,) = torch.autograd.grad(teacher.module(s, data[IMASK]).sum(), s)
    keep = data[IMASK][..., None]
    expected = torch.where(keep & (grad != 0), data[CLEAN_OBS_KEY] - airspace_kappa() * grad.sign(),
                           data[CLEAN_OBS_KEY])
    assert torch.equal(data[ADV_OBS_KEY], expected)
    assert not data[CORRUPTED_KEY].any() and torch.equal(data[OBS_KEY], data[CLEAN_OBS_KEY])
    assert (data[ADV_OBS_KEY] != data[CLEAN_OBS_KEY]).any()


def test_clean_key_equals_untransformed_env():
    base = TinyAirspace(seed=7).rollout(5, policy=fixed_policy)
    data = spoofed(env_seed=7, prob=0.7).rollout(5, policy=fixed_policy)
    assert torch.equal(data[CLEAN_OBS_KEY], base[OBS_KEY])
    assert torch.equal(data["next", CLEAN_OBS_KEY], base["next", OBS_KEY])
    assert not torch.equal(data["next", OBS_KEY], base["next", OBS_KEY])  # and something was corrupted


def test_reset_is_transformed():
    env = spoofed(prob=1.0)
    td = env.reset()
    corrupted = td[CORRUPTED_KEY].squeeze(-1)
    assert torch.equal(corrupted, td[MASK])
    assert torch.equal(td[OBS_KEY][corrupted], td[ADV_OBS_KEY][corrupted])


# --------------------------------------------------------------------------- R
def _binomial_ok(k: int, n: int, p: float, z: float = 4.5) -> bool:
    if p in (0.0, 1.0):
        return k == round(p * n)
    return abs(k / n - p) <= z * math.sqrt(p * (1 - p) / n)


def test_empirical_corruption_rate_matches_scalar_r():
    env = spoofed(b=4, n=9, prob=0.3, attack="uniform")
    data = env.rollout(40, policy=fixed_policy)
    flags, active = data["next", CORRUPTED_KEY].squeeze(-1), data["next", MASK]
    assert _binomial_ok(int(flags[active].sum()), int(active.sum()), 0.3)
    assert not flags[~active].any()


def test_empirical_corruption_rate_matches_per_env_r_in_one_rollout():
    """An evaluation sweep over R as one batched rollout: one R per env (tensor [B])."""
    r = torch.tensor([0.0, 0.1, 0.5, 1.0])
    env = spoofed(b=4, n=9, prob=r, attack="uniform")
    data = env.rollout(40, policy=fixed_policy)
    flags, active = data["next", CORRUPTED_KEY].squeeze(-1), data["next", MASK]
    for i, p in enumerate(r.tolist()):
        assert _binomial_ok(int(flags[i][active[i]].sum()), int(active[i].sum()), p), (i, p)
    # the binomial check can fail: env 1 is far from env 2's R
    assert not _binomial_ok(int(flags[1][active[1]].sum()), int(active[1].sum()), 0.5)


def test_first_order_rate_and_box():
    env = spoofed(b=2, n=5, prob=0.4)
    data = env.rollout(20, policy=fixed_policy)
    flags, active = data["next", CORRUPTED_KEY].squeeze(-1), data["next", MASK]
    assert _binomial_ok(int(flags[active].sum()), int(active.sum()), 0.4)
    assert within_box(data["next"], airspace_kappa())


def test_curriculum_changes_r_without_rebuilding():
    env = spoofed(prob=0.0, attack="uniform")
    td = env.reset()
    env.transform.corruption_prob = 1.0
    td = env.step(fixed_policy(td))
    assert torch.equal(td["next", CORRUPTED_KEY].squeeze(-1), td["next", MASK])
    env.transform.corruption_prob = torch.tensor([0.0, 1.0, 0.0])  # scalar -> per env
    td = env.step(fixed_policy(td["next"].clone()))
    assert td["next", CORRUPTED_KEY].squeeze(-1).any(-1).tolist() == [False, True, False]
    env.transform.corruption_prob = 0.0
    td = env.step(fixed_policy(td["next"].clone()))
    assert not td["next", CORRUPTED_KEY].any()


# --------------------------------------------------------------------------- torchrl integration
def test_inside_collector():
    env = spoofed(b=2, prob=0.5)
    collector = Collector(env, policy=None, frames_per_batch=8, total_frames=16,
                          auto_register_policy_transforms=False)
    batches = list(collector)
    collector.shutdown()
    assert len(batches) == 2
    for batch in batches:
        assert batch["next", ADV_OBS_KEY].shape == (2, 4, 4, 3, 6)
        assert within_box(batch["next"], airspace_kappa())
        assert not batch["next", OBS_KEY].requires_grad
    assert all(p.grad is None and not p.requires_grad for p in env.transform.teacher.parameters())


def test_vmas_navigation():
    vmas = pytest.importorskip("torchrl.envs.libs.vmas")
    base = vmas.VmasEnv("navigation", num_envs=4, continuous_actions=False, n_agents=2, seed=0)
    obs_dim = base.observation_spec[OBS_KEY].shape[-1]
    teacher = nn.Sequential(nn.Linear(obs_dim, 16), nn.Tanh(), nn.Linear(16, 1))
    env = TransformedEnv(base, GPSSpoofTransform(teacher, kappa=0.05, corruption_prob=0.5, seed=0))
    check_env_specs(env)
    data = env.rollout(6)["next"]
    assert data[ADV_OBS_KEY].shape == data[CLEAN_OBS_KEY].shape == (4, 6, 2, obs_dim)
    assert data[CORRUPTED_KEY].shape == (4, 6, 2, 1)
    d = (data[ADV_OBS_KEY] - data[CLEAN_OBS_KEY]).abs()
    assert (d <= 0.05 + 4 * EPS32 * (data[CLEAN_OBS_KEY].abs() + 0.05)).all() and d.amax() > 0.049
    flags = data[CORRUPTED_KEY].squeeze(-1)
    assert torch.equal(data[OBS_KEY][flags], data[ADV_OBS_KEY][flags])
    assert torch.equal(data[OBS_KEY][~flags], data[CLEAN_OBS_KEY][~flags])
    assert _binomial_ok(int(flags.sum()), flags.numel(), 0.5)


def test_gym_pendulum_linear_teacher_hand_numbers():
    """Root observation [3]; a linear teacher w = [1, -2, 0.5]: Xi = S - kappa*sign(w) = S - [.05, -.05, .2]."""
    gym = pytest.importorskip("torchrl.envs.libs.gym")
    teacher = nn.Linear(3, 1)
    with torch.no_grad():
        teacher.weight.copy_(torch.tensor([[1.0, -2.0, 0.5]]))
    env = TransformedEnv(gym.GymEnv("Pendulum-v1"),
                         GPSSpoofTransform(teacher, kappa=[0.05, 0.05, 0.2], corruption_prob=1.0,
                                           observation_key="observation", seed=0))
    check_env_specs(env)
    spec = env.observation_spec["observation"]
    assert torch.allclose(spec.space.high, torch.tensor([1.05, 1.05, 8.2]))  # widened by kappa
    data = env.rollout(4)
    for d in (data, data["next"]):
        expected = d["observation_clean"] - torch.tensor([0.05, -0.05, 0.2])
        assert torch.allclose(d["observation_adv"], expected, atol=1e-6)
        assert torch.equal(d["observation"], d["observation_adv"])
        assert d["corrupted"].shape == (4, 1) and d["corrupted"].all()


def test_non_finite_teacher_is_an_error_not_a_silent_no_op():
    """sign(NaN) would zero the attack while agents stay flagged corrupted: any policy would look robust."""
    teacher = td_critic(2)
    with torch.no_grad():
        for p in teacher.parameters():
            p.fill_(float("nan"))
    with pytest.raises(FloatingPointError, match="first_order attack: the model's value is not finite"):
        spoofed(teacher=teacher, prob=1.0).rollout(2, policy=fixed_policy)


def test_teacher_that_writes_no_value_key_is_named():
    teacher = td_critic(2)
    with pytest.raises(KeyError, match="wrote no 'nope'"):
        spoofed(teacher=teacher, value_key="nope", prob=1.0).rollout(2, policy=fixed_policy)


def test_inference_mode_raises_clear_error():
    env = spoofed()
    with torch.inference_mode(), pytest.raises(RuntimeError, match="inference_mode"):
        env.rollout(2, policy=fixed_policy)
    with torch.inference_mode():  # gradient-free attacks are fine
        spoofed(attack="uniform").rollout(2, policy=fixed_policy)


def test_determinism_with_seed():
    teacher = td_critic()
    a = spoofed(env_seed=1, prob=0.5, attack="pgd", teacher=teacher).rollout(4, policy=fixed_policy)
    b = spoofed(env_seed=1, prob=0.5, attack="pgd", teacher=teacher).rollout(4, policy=fixed_policy)
    c = spoofed(env_seed=1, prob=0.5, attack="pgd", teacher=teacher, seed=2).rollout(4, policy=fixed_policy)
    for key in (("next", OBS_KEY), ("next", ADV_OBS_KEY), ("next", CORRUPTED_KEY)):
        assert torch.equal(a[key], b[key])
    assert not torch.equal(a["next", CORRUPTED_KEY], c["next", CORRUPTED_KEY])
    env = spoofed(env_seed=1, prob=0.5, teacher=teacher)
    env.transform.set_seed(5)
    x = env.rollout(3, policy=fixed_policy)["next", CORRUPTED_KEY]
    env2 = spoofed(env_seed=1, prob=0.5, teacher=teacher, seed=5)
    assert torch.equal(x, env2.rollout(3, policy=fixed_policy)["next", CORRUPTED_KEY])


def test_teacher_frozen_and_graph_free():
    teacher = td_critic()
    env = spoofed(teacher=teacher)
    env.train()
    frozen = env.transform.teacher
    assert frozen is not teacher and not frozen.training  # a frozen copy, kept in eval mode
    assert all(p.requires_grad for p in teacher.parameters())  # the caller's module is untouched
    data = env.rollout(3, policy=fixed_policy)
    assert all(not p.requires_grad and p.grad is None for p in frozen.parameters())
    assert all(p.grad is None for p in teacher.parameters())
    for key in (OBS_KEY, ADV_OBS_KEY, CLEAN_OBS_KEY):
        assert data["next", key].grad_fn is None and not data["next", key].requires_grad
    assert "teacher.module.net.0.weight" in env.transform.state_dict()


def test_forward_on_stored_data_recomputes_from_clean():
    env = spoofed(prob=1.0, attack="uniform")
    data = env.rollout(3, policy=fixed_policy)["next"]
    t = env.transform
    t.corruption_prob = 0.0
    out = t.forward(data.clone())
    assert torch.equal(out[OBS_KEY], data[CLEAN_OBS_KEY]) and torch.equal(out[CLEAN_OBS_KEY], data[CLEAN_OBS_KEY])
    with pytest.raises(RuntimeError, match="stateful"):
        spoofed(attack="drag_off").transform.forward(data.clone())


def test_drag_off_partial_reset_keeps_other_envs():
    attack = DragOffAttack(rate=1.0, duration=50)
    env = spoofed(b=2, prob=1.0, attack=attack, horizon=None)
    td = env.reset()
    for _ in range(3):
        td = env.step(fixed_policy(td))["next"].clone()
    before = attack._elapsed.clone()
    assert (before[:, :-1] == 4).all()  # reset + 3 steps
    env.reset(TensorDict({"_reset": torch.tensor([[True], [False]])}, batch_size=[2]))
    assert (attack._elapsed[0, :-1] == 1).all()  # new episode, new capture
    assert torch.equal(attack._elapsed[1], before[1])  # untouched by the partial reset


# --------------------------------------------------------------------------- errors
def test_bad_inputs_raise():
    with pytest.raises(ValueError, match="kappa"):
        GPSSpoofTransform(None, kappa=[-1.0, 0, 0, 0, 0, 0])
    with pytest.raises(ValueError, match="kappa"):
        GPSSpoofTransform(None, kappa=[float("nan")])
    with pytest.raises(ValueError, match="event shape"):
        spoofed(kappa=[1.0, 2.0]).observation_spec
    with pytest.raises(ValueError, match="event shape"):
        spoofed(kappa=torch.ones(3, 3, 6)).observation_spec  # kappa may not carry agent dims
    for r in (-0.1, 1.5, float("nan")):
        with pytest.raises(ValueError, match="corruption_prob"):
            airspace_spoof_transform(None, corruption_prob=r)
    env = spoofed()
    with pytest.raises(ValueError, match="corruption_prob"):
        env.transform.corruption_prob = torch.tensor([0.1, 0.2])  # B = 3
    with pytest.raises(ValueError, match="corruption_prob"):
        spoofed(prob=torch.tensor([0.1, 0.2])).observation_spec
    td = env.reset()
    td["agents", "observation"][0, 0, 0, 0] = float("nan")
    with pytest.raises(ValueError, match="NaN"):
        env.transform._call(td)
    with pytest.raises(ValueError, match="observation key"):
        airspace_spoof_transform(TensorDictModule(nn.Identity(), in_keys=["x"], out_keys=["v"]))
    with pytest.raises(TypeError, match="teacher"):
        airspace_spoof_transform(lambda x: x)
    with pytest.raises(ValueError, match="critic"):
        spoofed(teacher=None).rollout(1, policy=fixed_policy)


# --------------------------------------------------------------------------- generic defaults, airspace factory
def test_generic_defaults_and_airspace_factory():
    """GPSSpoofTransform needs kappa and reads no mask by default; airspace_spoof_transform adds the airspace's."""
    with pytest.raises(TypeError, match="kappa"):
        GPSSpoofTransform(None)
    with pytest.raises(ValueError, match="kappa"):
        GPSSpoofTransform(None, kappa=None)
    generic = GPSSpoofTransform(None, kappa=0.05)
    assert generic.agent_mask_key is None and generic.entry_mask_key is None
    t = airspace_spoof_transform(None)
    assert torch.equal(t.kappa, airspace_kappa()) and t.agent_mask_key == MASK and t.entry_mask_key == IMASK
    assert torch.equal(airspace_spoof_transform(None, kappa_dg=30.0).kappa, airspace_kappa(kappa_dg=30.0))
    assert torch.equal(airspace_spoof_transform(None, kappa=0.5).kappa, torch.tensor(0.5))
    assert airspace_spoof_transform(None, entry_mask_key=None).entry_mask_key is None
    with pytest.raises(ValueError, match="kappa"):
        airspace_spoof_transform(None, kappa=0.5, kappa_dg=30.0)
    # without the masks the padded slot is corrupted too; with them never
    bare = TransformedEnv(TinyAirspace(), GPSSpoofTransform(None, kappa=airspace_kappa(), corruption_prob=1.0,
                                                            attack="uniform", seed=0))
    assert bare.reset()[CORRUPTED_KEY].all()
    masked = TransformedEnv(TinyAirspace(), airspace_spoof_transform(None, corruption_prob=1.0, attack="uniform",
                                                                     seed=0))
    assert not masked.reset()[CORRUPTED_KEY][..., -1, :].any()


# --------------------------------------------------------------------------- AirspaceEnv (lead's env)
def _airspace():
    cfg = ScenarioConfig(n_slots=8, horizon=30, arrival_rate=1.0 / 30.0, min_headway=5.0)
    return AirspaceEnv(cfg, batch_size=[2], seed=0)


def _paper_critic(env):
    return make_actor_critic(env, hidden=16).critic


def test_airspace_env_specs_and_collector():
    base = _airspace()
    env = TransformedEnv(base, airspace_spoof_transform(_paper_critic(base), corruption_prob=0.5, seed=0))
    check_env_specs(env)
    collector = Collector(env, policy=None, frames_per_batch=2 * 25, total_frames=2 * 25,
                          auto_register_policy_transforms=False)
    batch = next(iter(collector))
    collector.shutdown()
    nxt = batch["next"]
    assert nxt[ADV_OBS_KEY].shape == (2, 25, 8, 6, 6)
    assert nxt[MASK].any(), "no aircraft spawned in the test window"
    assert within_box(nxt, airspace_kappa())
    flags = nxt[CORRUPTED_KEY].squeeze(-1)
    assert not flags[~nxt[MASK]].any()
    assert (nxt[ADV_OBS_KEY] != nxt[CLEAN_OBS_KEY])[nxt[MASK]].any()
    assert _binomial_ok(int(flags[nxt[MASK]].sum()), int(nxt[MASK].sum()), 0.5)


@pytest.mark.parametrize("attack", ["drag_off", "shared_source"])
def test_airspace_env_persistent_attacks(attack):
    base = _airspace()
    env = TransformedEnv(base, airspace_spoof_transform(None, corruption_prob=0.5, attack=attack, seed=0))
    check_env_specs(env)
    nxt = env.rollout(25)["next"]
    assert within_box(nxt, airspace_kappa())
    assert not nxt[CORRUPTED_KEY].squeeze(-1)[~nxt[MASK]].any()


def test_compaction_and_adv_for_all_options():
    """Running the attack only on the agents that need Xi gives the same Xi as the full batch."""
    teacher = td_critic()
    full = spoofed(prob=0.5, teacher=teacher, compact=False).rollout(3, policy=fixed_policy)["next"]
    compact = spoofed(prob=0.5, teacher=teacher).rollout(3, policy=fixed_policy)["next"]
    assert torch.equal(full[ADV_OBS_KEY], compact[ADV_OBS_KEY]) and torch.equal(full[OBS_KEY], compact[OBS_KEY])
    lazy = spoofed(prob=0.5, teacher=teacher, adv_for_all=False).rollout(3, policy=fixed_policy)["next"]
    flags = lazy[CORRUPTED_KEY].squeeze(-1)
    assert torch.equal(lazy[CORRUPTED_KEY], full[CORRUPTED_KEY]) and flags.any()
    assert torch.equal(lazy[ADV_OBS_KEY][flags], full[ADV_OBS_KEY][flags])
    assert torch.equal(lazy[ADV_OBS_KEY][~flags], lazy[CLEAN_OBS_KEY][~flags])


def test_adversarial_observation_on_stored_batch_matches_rollout():
    """Xi recomputed in one batched call on collected data equals the per-step Xi, flags untouched."""
    env = spoofed(prob=0.5)
    data = env.rollout(4, policy=fixed_policy)
    nxt = data["next"]
    before = nxt.clone()
    xi = env.transform.adversarial_observation(nxt)
    # first_order is deterministic; a batched matmul may flip the sign of a ~0 gradient entry, rarely
    assert (xi == nxt[ADV_OBS_KEY]).float().mean() > 0.99
    assert not torch.equal(xi, nxt[CLEAN_OBS_KEY])
    assert (nxt == before).all()


def test_white_box_policy_kl_target_is_held_by_reference():
    """policy_kl against the evaluated policy: not frozen, mode unchanged, not in the env's state_dict."""
    policy = nn.Sequential(nn.Flatten(-2), nn.Linear(18, 3))
    env = spoofed(prob=1.0, teacher=None, attack=make_attack("policy_kl", policy=policy, steps=3))
    policy.train()
    env.eval()
    data = env.rollout(2, policy=fixed_policy)["next"]
    assert policy.training and all(p.requires_grad and p.grad is None for p in policy.parameters())
    assert not any("policy" in k for k in env.transform.state_dict())
    assert within_box(data, airspace_kappa()) and not torch.equal(data[OBS_KEY], data[CLEAN_OBS_KEY])
