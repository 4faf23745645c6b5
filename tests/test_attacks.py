"""Attack library: the box of eq:uncertainty_set, Theorem 1, Corollary 1, Theorem 2, and each attack."""

from __future__ import annotations

import itertools
import math

import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn

from torchrl_suas.models import make_actor_critic
from torchrl_suas.transforms import (
    ATTACKS,
    AttackContext,
    DragOffAttack,
    FirstOrderAttack,
    GPSSpoofTransform,
    MixedAttack,
    PGDAttack,
    PolicyKLAttack,
    RandomSignAttack,
    SharedSourceAttack,
    UniformAttack,
    airspace_kappa,
    airspace_spoof_transform,
    first_order_xi,
    make_attack,
    project,
)

OBS, IMASK, MASK = ("agents", "observation"), ("agents", "intruder_mask"), ("agents", "mask")
EPS32 = torch.finfo(torch.float32).eps


# --------------------------------------------------------------------------- helpers
class RowMLP(nn.Module):
    """A small smooth critic/actor on one agent's observation [*A, R, F] -> [*A, out]."""

    def __init__(self, rows: int, feats: int, out: int = 1, scale: float = 1.0):
        super().__init__()
        self.scale = scale
        self.net = nn.Sequential(nn.Linear(rows * feats, 32), nn.Tanh(), nn.Linear(32, out))

    def forward(self, x):
        return self.net(x.flatten(-2) / self.scale)


def airspace_td(b: int, n: int, m: int, seed: int = 0, pad_last: bool = True, absent_p: float = 0.3):
    """A tensordict with the AirspaceEnv keys, random physical-ish values and masks."""
    g = torch.Generator().manual_seed(seed)
    scale = torch.tensor([2000.0, 2000.0, math.pi, 20.0, 5000.0, 2.57])
    obs = (torch.rand(b, n, 1 + m, 6, generator=g) * 2 - 1) * scale
    imask = torch.rand(b, n, 1 + m, generator=g) > absent_p
    imask[..., 0] = True
    mask = torch.ones(b, n, dtype=torch.bool)
    if pad_last:
        mask[:, -1] = False
    imask &= mask[..., None]
    obs = obs * imask[..., None]
    agents = TensorDict({"observation": obs, "intruder_mask": imask, "mask": mask}, batch_size=[b, n])
    return TensorDict({"agents": agents}, batch_size=[b])


def box_tolerance(clean: torch.Tensor, kappa: torch.Tensor) -> torch.Tensor:
    """Float32 rounding slack of S + delta: a few ulps of the magnitudes involved."""
    return 4 * EPS32 * (clean.abs() + kappa)


def make(name: str, rows: int, feats: int):
    critic, policy = RowMLP(rows, feats, 1, scale=1000.0), RowMLP(rows, feats, 3, scale=1000.0)
    if name == "policy_kl":
        return critic, make_attack(name, policy=policy, steps=3)
    if name == "pa_ad":
        return critic, make_attack(name, director=RowMLP(rows, feats, 3, scale=1000.0), policy=policy, steps=3)
    if name == "pgd":
        return critic, make_attack(name, steps=3)
    if name == "drag_off":
        return critic, make_attack(name, rate=20.0)
    if name == "shared_source":
        return critic, make_attack(name, radius=2500.0)
    return critic, make_attack(name)


# --------------------------------------------------------------------------- property test, every attack
@pytest.mark.parametrize("name", sorted(ATTACKS))
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    seed=st.integers(0, 2**16),
    b=st.integers(1, 3),
    n=st.integers(2, 4),
    m=st.integers(1, 3),
    kappa=st.lists(st.sampled_from([0.0, 0.01, 0.5, 3.0, 60.0, 250.0]), min_size=6, max_size=6),
    prob=st.sampled_from([0.0, 0.5, 1.0]),
)
def test_box_and_masks_every_attack(name, seed, b, n, m, kappa, prob):
    """|Xi - S| <= kappa on every entry; padded slots and absent rows are bit-identical to S."""
    critic, attack = make(name, 1 + m, 6)
    t = airspace_spoof_transform(critic, kappa=kappa, corruption_prob=prob, attack=attack, seed=seed)
    k = torch.tensor(kappa)
    for step in range(3):  # several steps: the persistent attacks accumulate state
        td = t._call(airspace_td(b, n, m, seed=seed + step))
        clean, adv, obs = td[("agents", "observation_clean")], td[("agents", "observation_adv")], td[OBS]
        flag = td[("agents", "corrupted")].squeeze(-1)
        keep = td[IMASK][..., None] & td[MASK][..., None, None]
        bound = torch.where(keep, k, 0.0)
        for x in (adv, obs):
            assert ((x - clean).abs() <= bound + box_tolerance(clean, bound)).all()
            assert torch.equal(x[~keep.expand_as(x)], clean[~keep.expand_as(x)])
        assert not flag[~td[MASK]].any()
        assert torch.equal(obs[~flag], clean[~flag])
        assert torch.equal(obs[flag], adv[flag])


# --------------------------------------------------------------------------- Theorem 1 on a linear critic
def test_first_order_linear_critic_exact_and_box_minimiser():
    """V(s) = w.s + c: Xi = S - kappa*sign(w) exactly (hand numbers), and the minimum over the corners."""
    w = torch.tensor([2.0, -1.0, 0.5, 0.0], dtype=torch.float64)
    critic = nn.Linear(4, 1, dtype=torch.float64)
    with torch.no_grad():
        critic.weight.copy_(w[None])
        critic.bias.fill_(0.3)
    s = torch.tensor([[1.0, 2.0, 3.0, -4.0]], dtype=torch.float64)
    kappa = torch.tensor([0.1, 0.2, 0.3, 0.4], dtype=torch.float64)
    xi = FirstOrderAttack(critic)(s, kappa, AttackContext(event_dims=1))
    assert torch.equal(xi, torch.tensor([[0.9, 2.2, 2.7, -4.0]], dtype=torch.float64))
    assert torch.equal(xi, first_order_xi(s, w.expand_as(s), kappa))
    v_xi = critic(xi).item()
    assert v_xi == pytest.approx(0.95 + 0.3, abs=1e-12)  # V(S) - ||kappa*w||_1 = 1.8 - 0.55
    corners = torch.tensor(list(itertools.product([-1.0, 1.0], repeat=4)), dtype=torch.float64)
    values = critic(s + corners * kappa).squeeze(-1)
    assert values.min().item() == pytest.approx(v_xi, abs=1e-12)
    # and no interior point of the box beats it
    u = torch.rand(2000, 4, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    assert (critic(s + (2 * u - 1) * kappa) >= v_xi - 1e-12).all()


# --------------------------------------------------------------------------- Corollary 1 and Theorem 2
class Quadratic(nn.Module):
    """V(s) = a.s + 1/2 sum_i q_i s_i^2: grad V = a + q*s, Hessian diag(q), L_V = max|q_i|."""

    def __init__(self, a, q):
        super().__init__()
        self.register_buffer("a", torch.tensor(a, dtype=torch.float64))
        self.register_buffer("q", torch.tensor(q, dtype=torch.float64))

    def forward(self, s):
        return (s * self.a + 0.5 * self.q * s**2).sum(-1, keepdim=True)


QUAD = dict(a=[1.0, 2.0, -3.0], q=[2.0, -4.0, 5.0])
S_QUAD = torch.tensor([[1.0, -1.0, 0.5]], dtype=torch.float64)
K_QUAD = torch.tensor([0.1, 0.1, 0.2], dtype=torch.float64)


def test_corollary1_first_order_drop_on_quadratic():
    """Hand numbers: grad V(S) = [3, 6, -0.5]; the remainder of eq:first_order_value_drop is 0.09 eps^2."""
    v = Quadratic(**QUAD)
    assert v(S_QUAD).item() == pytest.approx(-2.875, abs=1e-12)
    xi = FirstOrderAttack(v)(S_QUAD, K_QUAD, AttackContext(event_dims=1))
    assert torch.allclose(xi, torch.tensor([[0.9, -1.1, 0.7]], dtype=torch.float64), atol=1e-15)
    assert v(xi).item() == pytest.approx(-3.785, abs=1e-12)
    for eps in (1.0, 0.5, 0.1, 0.01):
        k = eps * K_QUAD
        xi = FirstOrderAttack(v)(S_QUAD, k, AttackContext(event_dims=1))
        predicted = v(S_QUAD).item() - eps * 1.0  # ||kappa * grad V||_1 = 0.3 + 0.6 + 0.1
        remainder = v(xi).item() - predicted  # = 1/2 sum q (eps kappa)^2 = 0.09 eps^2
        assert remainder == pytest.approx(0.09 * eps**2, rel=1e-9, abs=1e-15)
        assert abs(remainder) <= 2.5 * (k**2).sum().item()  # Theorem 2 with L_V = 5


def test_theorem2_gap_to_brute_force_box_minimum_on_quadratic():
    """The exact box minimum (grid brute force, tiny state) is -3.81 (hand); the gap to Corollary 1's
    estimate -3.875 is 0.065 <= (L_V/2)||kappa||^2 = 0.15 (eq:remainder_bound)."""
    v = Quadratic(**QUAD)
    axes = [torch.linspace(-k, k, 41, dtype=torch.float64) for k in K_QUAD.tolist()]
    grid = torch.stack(torch.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    exact = v(S_QUAD + grid).min().item()
    assert exact == pytest.approx(-3.81, abs=1e-9)  # the coordinate-3 minimum is interior (delta = 0.1)
    estimate = v(S_QUAD).item() - 1.0
    bound = 0.5 * 5.0 * (K_QUAD**2).sum().item()
    assert bound == pytest.approx(0.15)
    assert abs(exact - estimate) == pytest.approx(0.065, abs=1e-9)
    assert abs(exact - estimate) <= bound
    xi = FirstOrderAttack(v)(S_QUAD, K_QUAD, AttackContext(event_dims=1))
    assert v(xi).item() - exact == pytest.approx(0.025, abs=1e-9)  # FO is not exact off the linear regime


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_theorem2_bound_random_quadratics(seed):
    """Random separable quadratics: |min_box V - (V(S) - ||kappa grad V||_1)| <= L_V/2 ||kappa||^2."""
    g = torch.Generator().manual_seed(seed)
    a, q = (torch.randn(3, generator=g, dtype=torch.float64) for _ in range(2))
    q = 4 * q
    v = Quadratic(a.tolist(), q.tolist())
    s = torch.randn(1, 3, generator=g, dtype=torch.float64)
    k = 0.1 + torch.rand(3, generator=g, dtype=torch.float64)
    axes = [torch.linspace(-ki, ki, 61, dtype=torch.float64) for ki in k.tolist()]
    grid = torch.stack(torch.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    exact = v(s + grid).min().item()
    grad = a + q * s[0]
    estimate = v(s).item() - (k * grad).abs().sum().item()
    assert abs(exact - estimate) <= 0.5 * q.abs().max().item() * (k**2).sum().item() + 1e-9


def test_corollary1_to_first_order_on_smooth_mlp():
    """tanh MLP: the FO value drop matches ||kappa grad V||_1 up to O(|kappa|^2)."""
    torch.manual_seed(0)
    critic = nn.Sequential(nn.Linear(6, 16), nn.Tanh(), nn.Linear(16, 1)).double()
    s = torch.randn(5, 6, dtype=torch.float64)
    base = torch.rand(6, dtype=torch.float64) + 0.5
    x = s.clone().requires_grad_(True)
    (grad,) = torch.autograd.grad(critic(x).sum(), x)
    errors = []
    for eps in (1e-1, 1e-2, 1e-3):
        k = eps * base
        xi = FirstOrderAttack(critic)(s, k, AttackContext(event_dims=1))
        drop = (critic(s) - critic(xi)).squeeze(-1)
        predicted = (k * grad).abs().sum(-1)
        errors.append(((drop - predicted).abs() / predicted).max().item())
    assert errors[1] < errors[0] / 5 and errors[2] < errors[1] / 5  # relative error is O(eps)
    assert errors[2] < 1e-2


# --------------------------------------------------------------------------- pgd against first_order
def _attention_critic(n: int, m: int, **overrides):
    """The paper's attention critic (torchrl_suas.models) for an [n, 1 + m, 6] observation."""
    from torchrl.data import Categorical, Unbounded

    obs_spec = Unbounded(shape=(n, 1 + m, 6))
    return make_actor_critic(obs_spec, action_spec=Categorical(3, shape=(n,)), hidden=16, **overrides)


def test_pgd_drops_value_at_least_as_much_as_first_order():
    """On the attention critic with its mask input."""
    b, n, m = 4, 6, 5
    ac = _attention_critic(n, m)
    td = airspace_td(b, n, m, seed=3, pad_last=False)
    critic = ac.critic.requires_grad_(False)
    value = lambda x: critic(td.clone().set(OBS, x))[("agents", "state_value")].squeeze(-1)  # noqa: E731
    kappa = airspace_kappa().expand(1 + m, 6) * td[IMASK][..., None]
    ctx = AttackContext(generator=torch.Generator().manual_seed(0), event_dims=2, critic=critic,
                        tensordict=td, obs_key=OBS, value_key=("agents", "state_value"))
    s = td[OBS]
    with torch.no_grad():
        v_fo = value(FirstOrderAttack()(s, kappa, ctx))
        v_pgd = value(PGDAttack(steps=10)(s, kappa, ctx))
        v_clean = value(s)
    assert (v_fo < v_clean).float().mean() > 0.9  # the closed form does attack
    assert v_pgd.mean() <= v_fo.mean() + 1e-6 * v_fo.abs().mean()
    assert (v_pgd <= v_fo + 1e-5 * (1 + v_fo.abs())).float().mean() >= 0.9


# --------------------------------------------------------------------------- policy_kl
def _kl_of(policy_logits, s, xi):
    p, q = torch.log_softmax(policy_logits(s), -1), torch.log_softmax(policy_logits(xi), -1)
    return (p.exp() * (p - q)).sum(-1)


def test_policy_kl_beats_uniform_noise_plain_module():
    torch.manual_seed(0)
    policy = RowMLP(3, 6, 3, scale=100.0)
    s = torch.randn(64, 3, 6) * 100
    kappa = torch.full((3, 6), 20.0)
    ctx = AttackContext(generator=torch.Generator().manual_seed(1), event_dims=2)
    with torch.no_grad():
        kl_attack = _kl_of(policy, s, PolicyKLAttack(policy, steps=10)(s, kappa, ctx))
        kl_noise = _kl_of(policy, s, UniformAttack()(s, kappa, ctx))
    assert (kl_attack > 0).all()
    assert kl_attack.mean() > 2 * kl_noise.mean()
    assert (kl_attack >= kl_noise - 1e-7).float().mean() > 0.9


def test_policy_kl_with_probabilistic_actor():
    """The paper's ProbabilisticActor (get_dist path, reads the intruder mask from the tensordict)."""
    b, n, m = 2, 4, 5
    ac = _attention_critic(n, m, policy_init_scale=1.0)  # a non-uniform initial policy
    td = airspace_td(b, n, m, seed=5, pad_last=False)
    kappa = airspace_kappa().expand(1 + m, 6) * td[IMASK][..., None]
    ctx = AttackContext(generator=torch.Generator().manual_seed(0), event_dims=2, tensordict=td, obs_key=OBS)
    attack = PolicyKLAttack(ac.policy, steps=5)
    xi = attack(td[OBS], kappa, ctx)
    assert ((xi - td[OBS]).abs() <= kappa + box_tolerance(td[OBS], kappa)).all()
    logits = lambda x: ac.policy.get_dist(td.clone().set(OBS, x)).logits  # noqa: E731
    with torch.no_grad():
        kl = _kl_of(logits, td[OBS], xi)
        kl_noise = _kl_of(logits, td[OBS], UniformAttack()(td[OBS], kappa, ctx))
    assert (kl > 0).all() and kl.mean() > 2 * kl_noise.mean()
    assert all(p.grad is None for p in ac.policy.parameters())


# --------------------------------------------------------------------------- drag_off
def _flat_td(obs, mask=None):
    b, n = obs.shape[:2]
    agents = {"observation": obs}
    if mask is not None:
        agents["mask"] = mask
    return TensorDict({"agents": TensorDict(agents, batch_size=[b, n])}, batch_size=[b])


def test_drag_off_walk_is_smooth_capped_and_persistent():
    """rate 2, dt 1, cap 5, duration 4: offsets 2, 4, 5, 5 along one direction, then released."""
    attack = DragOffAttack(rate=2.0, cap=5.0, duration=4, position_idx=(0, 1))
    t = GPSSpoofTransform(None, kappa=[10.0, 10.0, 1.0], corruption_prob=1.0, attack=attack, seed=0)
    s = torch.tensor([[[100.0, -50.0, 3.0], [0.0, 0.0, 1.0]]])  # one env, two agents, [x, y, v]
    norms, directions, flags = [], [], []
    for step in range(6):
        if step == 1:
            t.corruption_prob = 0.0  # no new capture after the first step: the walk must persist
        td = t._call(_flat_td(s.clone()))
        off = td[OBS] - s
        assert torch.equal(off[..., 2], torch.zeros(1, 2))  # only the position features move
        norms.append(off[..., :2].norm(dim=-1))
        directions.append(off[..., :2] / off[..., :2].norm(dim=-1, keepdim=True).clamp_min(1e-9))
        flags.append(td[("agents", "corrupted")].squeeze(-1))
    expected = torch.tensor([2.0, 4.0, 5.0, 5.0, 0.0, 0.0])
    for i, e in enumerate(expected.tolist()):
        assert torch.allclose(norms[i], torch.full((1, 2), e), atol=1e-5), (i, norms[i])
        assert bool(flags[i].all()) == (e > 0)
    for i in range(1, 4):
        assert torch.allclose(directions[i], directions[0], atol=1e-6)  # committed direction
    assert not torch.allclose(directions[0][0, 0], directions[0][0, 1])  # independent per agent


def test_drag_off_row_layout_default_cap_and_relative_rows():
    """Airspace rows: the ownship row moves by +o, intruder (relative) rows by -o; cap = kappa_xy."""
    attack = DragOffAttack(rate=25.0, duration=10)  # reaches the 60 m default cap at the third step
    t = airspace_spoof_transform(None, corruption_prob=1.0, attack=attack, seed=1, entry_mask_key=None)
    s = torch.zeros(1, 1, 3, 6)
    s[..., 0] = torch.tensor([1000.0, 30.0, -30.0])
    for step, expected in enumerate([25.0, 50.0, 60.0, 60.0]):
        td = t._call(_flat_td(s.clone()))
        off = td[OBS] - s
        own = off[0, 0, 0, :2]
        assert own.norm().item() == pytest.approx(expected, rel=1e-5)
        assert torch.allclose(off[0, 0, 1:, :2], -own.expand(2, 2), atol=1e-4)
        assert torch.equal(off[..., 2:], torch.zeros(1, 1, 3, 4))


def test_drag_off_state_reset_per_episode_and_slot():
    attack = DragOffAttack(rate=1.0, cap=50.0, duration=100, position_idx=(0,))
    t = airspace_spoof_transform(None, kappa=100.0, corruption_prob=1.0, attack=attack, seed=0)
    s = torch.zeros(2, 3, 2)
    for _ in range(3):
        td = t._call(_flat_td(s.clone()))
    assert torch.allclose(td[OBS][..., 0].abs(), torch.full((2, 3), 3.0))
    attack.reset_state(torch.tensor([True, False]))  # new episode in env 0 only
    t.corruption_prob = 0.0
    td = t._call(_flat_td(s.clone()))
    assert torch.equal(td[OBS][0], s[0]) and torch.allclose(td[OBS][1, :, 0].abs(), torch.full((3,), 4.0))
    attack.release(torch.tensor([[False, False, False], [True, False, False]]))  # slot (1, 0) left
    mask = torch.tensor([[True] * 3, [True, True, False]])  # slot (1, 2) becomes padding
    td = t._call(_flat_td(s.clone(), mask))
    assert torch.allclose(td[OBS][1, :, 0].abs(), torch.tensor([0.0, 5.0, 0.0]))
    t.corruption_prob = 1.0
    td = t._call(_flat_td(s.clone(), torch.ones(2, 3, dtype=torch.bool)))
    assert torch.allclose(td[OBS][1, :, 0].abs(), torch.tensor([1.0, 6.0, 1.0]))  # fresh walks restart


# --------------------------------------------------------------------------- shared_source
def _three_aircraft():
    """One airspace, aircraft A (0,0), B (100,0), C (5000,0); each sees the others within 500 m."""
    pos = torch.tensor([[0.0, 0.0], [100.0, 0.0], [5000.0, 0.0]])
    obs = torch.zeros(1, 3, 2, 6)
    imask = torch.zeros(1, 3, 2, dtype=torch.bool)
    obs[0, :, 0, :2] = pos
    imask[0, :, 0] = True
    obs[0, 0, 1, :2], imask[0, 0, 1] = pos[1] - pos[0], True  # A sees B
    obs[0, 1, 1, :2], imask[0, 1, 1] = pos[0] - pos[1], True  # B sees A
    agents = TensorDict({"observation": obs, "intruder_mask": imask, "mask": torch.ones(1, 3, dtype=torch.bool)},
                        batch_size=[1, 3])
    return TensorDict({"agents": agents}, batch_size=[1]), pos


def test_shared_source_consistent_across_agents():
    """Spoofer at (-400, 0), r = 450: A inside, B and C outside; offset o = (30, -40)."""
    o = torch.tensor([30.0, -40.0])
    attack = SharedSourceAttack(radius=450.0, position=[-400.0, 0.0], offset=o.tolist())
    t = airspace_spoof_transform(None, corruption_prob=1.0, attack=attack, seed=0)
    td, pos = _three_aircraft()
    td = t._call(td)
    obs, clean = td[OBS][0], td[("agents", "observation_clean")][0]
    d = obs - clean
    assert torch.allclose(d[0, 0, :2], o)  # A's own fix is spoofed
    assert torch.allclose(d[0, 1, :2], -o)  # A sees B (not spoofed) relative to its spoofed self
    assert torch.allclose(d[1, 0, :2], torch.zeros(2))  # B's own fix is fine
    assert torch.allclose(d[1, 1, :2], o)  # B receives A's spoofed broadcast
    assert torch.equal(d[2], torch.zeros(2, 6)) and torch.equal(d[..., 2:], torch.zeros(3, 2, 4))
    # consistency: every observer sees A at the same spoofed place, A + o
    a_seen_by_b = obs[1, 0, :2] + obs[1, 1, :2]
    assert torch.allclose(a_seen_by_b, obs[0, 0, :2]) and torch.allclose(a_seen_by_b, pos[0] + o)
    assert torch.allclose(obs[0, 0, :2] + obs[0, 1, :2], pos[1])  # B's position, seen by A, is true
    assert td[("agents", "corrupted")].squeeze(-1).tolist() == [[True, True, False]]


def test_shared_source_both_inside_and_default_draws():
    """A and B both inside: their relative rows do not move; the default offset has norm kappa_xy."""
    attack = SharedSourceAttack(radius=300.0, position=[50.0, 0.0])
    t = airspace_spoof_transform(None, corruption_prob=1.0, attack=attack, seed=0)
    td, _ = _three_aircraft()
    td = t._call(td)
    d = td[OBS][0] - td[("agents", "observation_clean")][0]
    o = d[0, 0, :2]
    assert o.norm().item() == pytest.approx(60.0, rel=1e-5)
    assert torch.allclose(d[1, 0, :2], o) and torch.allclose(d[:2, 1, :2], torch.zeros(2, 2))
    # drawn spoofer position: at an active aircraft's true position, fixed for the episode
    attack2 = SharedSourceAttack(radius=10.0)
    t2 = airspace_spoof_transform(None, corruption_prob=1.0, attack=attack2, seed=3)
    for _ in range(2):
        td2, pos = _three_aircraft()
        t2._call(td2)
        p, _ = attack2.spoofer
        assert any(torch.allclose(p[0], q) for q in pos)
        assert td2[("agents", "corrupted")].squeeze(-1).sum() >= 1
    first = attack2.spoofer[0].clone()
    t2._call(_three_aircraft()[0])
    assert torch.equal(attack2.spoofer[0], first)


def test_random_sign_is_a_random_vertex_of_the_box_by_hand():
    """Xi - S = +-kappa on every entry with kappa > 0 (the vertices, where first_order lands too), 0 where
    kappa = 0; each sign about half the time; the same generator seed gives the same vertex."""
    obs = torch.tensor([[1.0, -2.0, 3.0, 0.5]]).expand(2000, 4)
    kappa = torch.tensor([60.0, 0.5, 0.0, 2.0])
    xi = RandomSignAttack()(obs, kappa, AttackContext(generator=torch.Generator().manual_seed(7)))
    delta = xi - obs
    assert torch.equal(delta.abs(), kappa.expand_as(delta))
    assert torch.equal(xi[:, 2], obs[:, 2])
    share = (delta[:, [0, 1, 3]] > 0).float().mean(0)
    assert ((share > 0.45) & (share < 0.55)).all()
    again = RandomSignAttack()(obs, kappa, AttackContext(generator=torch.Generator().manual_seed(7)))
    assert torch.equal(again, xi)


# --------------------------------------------------------------------------- registry, hygiene, errors
def test_registry():
    assert set(ATTACKS) == {"first_order", "pgd", "policy_kl", "uniform", "gaussian", "random_sign", "pa_ad",
                            "drag_off", "shared_source"}
    assert isinstance(make_attack("pgd", steps=4), PGDAttack) and make_attack("pgd", steps=4).steps == 4
    a = UniformAttack()
    assert make_attack(a) is a
    with pytest.raises(ValueError, match="unknown attack"):
        make_attack("nope")
    with pytest.raises(ValueError, match="steps"):
        make_attack("pgd", steps=0)
    with pytest.raises(ValueError, match="sigma"):
        make_attack("gaussian", sigma=-1.0)
    with pytest.raises(ValueError, match="duration"):
        make_attack("drag_off", duration=0)
    with pytest.raises(ValueError, match="policy"):
        make_attack("policy_kl", policy=None)


def test_white_box_critic_gets_no_grad_and_no_graph_survives():
    critic = RowMLP(2, 6)  # trainable (white-box): not frozen by the attack
    s = torch.randn(3, 4, 2, 6)
    kappa = torch.ones(2, 6)
    for attack in (FirstOrderAttack(critic), PGDAttack(critic, steps=2)):
        xi = attack(s, kappa, AttackContext(event_dims=2))
        assert xi.grad_fn is None and not xi.requires_grad
    assert all(p.requires_grad and p.grad is None for p in critic.parameters())
    with pytest.raises(ValueError, match="critic"):
        FirstOrderAttack()(s, kappa, AttackContext(event_dims=2))


def test_tensordict_critic_matches_plain_module():
    """A TensorDictModule critic (obs + mask in keys) gives the same Xi as the plain module."""
    mlp = RowMLP(3, 6, scale=100.0)
    tdm = TensorDictModule(lambda x, mask: mlp(x * mask[..., None]), in_keys=[OBS, IMASK],
                           out_keys=[("agents", "state_value")])
    td = airspace_td(2, 3, 2, seed=1)
    kappa = torch.where(td[IMASK][..., None], airspace_kappa(), 0.0)
    ctx = dict(event_dims=2, tensordict=td, obs_key=OBS)
    xi_td = FirstOrderAttack(tdm)(td[OBS], kappa, AttackContext(**ctx))
    xi_plain = FirstOrderAttack(lambda x: mlp(x * td[IMASK][..., None]))(td[OBS], kappa, AttackContext(**ctx))
    assert torch.equal(xi_td, xi_plain)
    assert not torch.equal(xi_td, td[OBS])
    assert set(td["agents"].keys()) == {"observation", "intruder_mask", "mask"}  # input untouched


def test_project_is_exact_on_zero_kappa():
    s = torch.tensor([1.0, 2.0, 3.0])
    xi = torch.tensor([float("nan"), 10.0, -10.0])
    out = project(xi, s, torch.tensor([0.0, 0.5, 1.0]))
    assert out.tolist() == [1.0, 2.5, 2.0]


# --------------------------------------------------------------------------- mixed attack
class _Shift(UniformAttack):
    """A deterministic stateless attack: ``Xi = S + c * kappa``."""

    def __init__(self, c: float):
        super().__init__()
        self.c = c

    def forward(self, obs, kappa, ctx):
        return obs + self.c * kappa


class _Record(_Shift):
    """:class:`_Shift` that records the agent batch and the tensordict it was called with."""

    def __init__(self, c: float):
        super().__init__(c)
        self.calls = []

    def forward(self, obs, kappa, ctx):
        self.calls.append((ctx.agent_shape(obs), ctx.tensordict))
        return super().forward(obs, kappa, ctx)


@pytest.mark.parametrize("compact", [False, True])
def test_mixed_attack_draws_a_component_per_agent_by_inverse_cdf(compact):
    """weights [1, 3] -> probabilities [0.25, 0.75]: an agent whose uniform draw u is < 0.25 gets the
    first component's Xi, the others the second's; the draw is the generator's next [*agent_shape]."""
    mix = MixedAttack([_Shift(1.0), _Shift(-1.0)], weights=[1, 3], compact=compact)
    assert mix.probabilities.tolist() == [0.25, 0.75]
    obs, kappa = torch.zeros(4, 50, 6), torch.full((6,), 2.0)
    xi = mix(obs, kappa, AttackContext(generator=torch.Generator().manual_seed(3)))
    u = torch.rand(4, 50, generator=torch.Generator().manual_seed(3))
    expected = torch.where((u < 0.25)[..., None], 2.0, -2.0).expand(4, 50, 6)
    assert torch.equal(xi, expected)
    share = float((xi[..., 0] > 0).float().mean())
    assert 0.15 < share < 0.35  # 200 draws at p = 0.25
    assert torch.equal(MixedAttack([_Shift(0.5)])(obs, kappa, AttackContext()), obs + 1.0)  # one component


@pytest.mark.parametrize("compact", [False, True])
def test_mixed_attack_gives_each_agent_its_components_xi(compact):
    """A mixture of the first-order attack on two critics: every agent's Xi is exactly that of one of
    them (the chosen one), and both are chosen."""
    critics = [RowMLP(3, 6, 1, scale=1000.0) for _ in range(2)]
    attacks = [FirstOrderAttack(critic=c) for c in critics]
    obs = airspace_td(3, 8, 2, seed=1)[OBS]
    kappa = airspace_kappa()
    ctx = AttackContext(generator=torch.Generator().manual_seed(0), event_dims=2)
    xi = MixedAttack(attacks, compact=compact)(obs, kappa, ctx)
    each = [a(obs, kappa, AttackContext(event_dims=2)) for a in attacks]
    assert not torch.equal(each[0], each[1])
    match = [(xi == x).flatten(-2).all(-1) for x in each]
    assert bool((match[0] | match[1]).all())
    assert bool((match[0] & ~match[1]).any()) and bool((match[1] & ~match[0]).any())


def test_a_compact_mixture_runs_each_component_on_the_agents_that_drew_it():
    """compact=True: each component sees only its agents, gathered into one [K] batch with the
    observation group's entries (the intruder mask of exactly those agents), and the mixture's Xi
    is the same as with compact=False. When the observation group is not batched over the agents
    (a root observation [B, N, R, F] in a [B] tensordict), every component sees the whole batch."""
    td = airspace_td(3, 8, 2, seed=4)
    obs, kappa = td[OBS], airspace_kappa()
    mask = td[MASK]

    def call(compact, tensordict=td, obs_key=OBS):
        parts = [_Record(1.0), _Record(-1.0), _Record(0.5)]
        ctx = AttackContext(generator=torch.Generator().manual_seed(5), event_dims=2, tensordict=tensordict,
                            obs_key=obs_key, agent_mask=mask)
        return MixedAttack(parts, compact=compact)(obs, kappa, ctx), parts

    full, parts = call(False)
    assert all(p.calls == [(torch.Size([3, 8]), td)] for p in parts)
    xi, parts = call(True)
    assert torch.equal(xi, full)
    pick = MixedAttack(parts).choice(obs, AttackContext(generator=torch.Generator().manual_seed(5), event_dims=2))
    for k, part in enumerate(parts):
        ((shape, sub),) = part.calls
        chosen = pick == k
        assert shape == (int(chosen.sum()),) and sub.batch_size == shape
        assert torch.equal(sub[IMASK], td[IMASK][chosen]) and torch.equal(sub[OBS], obs[chosen])
    root = TensorDict({"observation": obs}, batch_size=[3])
    xi, parts = call(True, tensordict=root, obs_key="observation")
    assert torch.equal(xi, full) and all(p.calls == [(torch.Size([3, 8]), root)] for p in parts)


def test_mixed_attack_rejects_bad_components_and_weights():
    with pytest.raises(ValueError, match="non-empty list of Attacks"):
        MixedAttack([])
    with pytest.raises(ValueError, match="non-empty list of Attacks"):
        MixedAttack([lambda obs, kappa, ctx: obs])
    with pytest.raises(ValueError, match="'drag_off' is stateful"):
        MixedAttack([UniformAttack(), DragOffAttack()])
    for weights in ([1.0], [0.0, 0.0], [1.0, -1.0], [1.0, float("nan")]):
        with pytest.raises(ValueError, match="weights must be 2 non-negative numbers"):
            MixedAttack([UniformAttack(), UniformAttack()], weights=weights)
    assert not MixedAttack([UniformAttack()]).needs_grad
    assert MixedAttack([UniformAttack(), FirstOrderAttack()]).needs_grad


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**16), weights=st.lists(st.floats(0.0, 5.0), min_size=3, max_size=3).filter(
    lambda w: sum(w) > 0.01), prob=st.sampled_from([0.0, 0.5, 1.0]), compact=st.booleans())
def test_mixed_attack_box_masks_and_seed(seed, weights, prob, compact):
    """The mixture in the transform: |Xi - S| <= kappa, padded slots and absent rows untouched, and
    the same seed gives the same Xi, with or without compacting."""
    critic, policy = RowMLP(3, 6, 1, scale=1000.0), RowMLP(3, 6, 3, scale=1000.0)

    def spoof():
        mix = MixedAttack([FirstOrderAttack(), make_attack("pgd", steps=2), PolicyKLAttack(policy, steps=2)],
                          weights=weights, compact=compact)
        return airspace_spoof_transform(critic, corruption_prob=prob, attack=mix, seed=seed)

    td = spoof()._call(airspace_td(2, 4, 2, seed=seed))
    clean, adv = td[("agents", "observation_clean")], td[("agents", "observation_adv")]
    keep = td[IMASK][..., None] & td[MASK][..., None, None]
    bound = torch.where(keep, airspace_kappa(), 0.0)
    assert ((adv - clean).abs() <= bound + box_tolerance(clean, bound)).all()
    assert torch.equal(adv[~keep.expand_as(adv)], clean[~keep.expand_as(adv)])
    again = spoof()._call(airspace_td(2, 4, 2, seed=seed))
    assert torch.equal(again[("agents", "observation_adv")], adv)
