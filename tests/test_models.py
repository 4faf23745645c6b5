"""Tests of the shared attention actor-critic (paper Fig. 2, Section III-B)."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Binary, Categorical, Composite, Unbounded
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_suas.envs import AirspaceEnv
from torchrl_suas.models import (
    ACTION_KEY,
    INTRUDER_MASK_KEY,
    LOG_PROB_KEY,
    LOGITS_KEY,
    OBSERVATION_KEY,
    VALUE_KEY,
    MaskedAttentionPooling,
    ObservationScales,
    SUASActorCriticConfig,
    SUASEncoder,
    make_actor_critic,
    normalize_rows,
)

M_INTRUDERS = 5
SMALL = dict(hidden=16, heads=2)


def make_specs(batch=(2,), n=3, m=M_INTRUDERS):
    agents = Composite(
        observation=Unbounded(shape=(*batch, n, 1 + m, 6)),
        intruder_mask=Binary(shape=(*batch, n, 1 + m), dtype=torch.bool),
        mask=Binary(shape=(*batch, n), dtype=torch.bool),
        shape=(*batch, n),
    )
    return Composite(agents=agents, shape=batch), Categorical(3, shape=(*batch, n))


def random_observation(lead, m=M_INTRUDERS, generator=None, n_present=None):
    """Physical observation [*lead, 1+m, 6] and mask; the first k intruder rows are real."""
    g = generator or torch.Generator().manual_seed(0)
    rows = 1 + m

    def u(lo, hi):
        return lo + (hi - lo) * torch.rand(*lead, rows, generator=g)

    own = torch.stack([u(0, 1e4), u(0, 1e4), u(-math.pi, math.pi), u(7.5, 36), u(0, 1e4),
                       2.57 * torch.randint(-1, 2, (*lead, rows), generator=g).float()], -1)
    rel = torch.stack([u(-500, 500), u(-500, 500)], -1)
    obs = own.clone()
    obs[..., 1:, :2] = rel[..., 1:, :]
    if n_present is None:
        n_present = torch.randint(0, m + 1, lead, generator=g)
    mask = torch.arange(rows).expand(*lead, rows) <= torch.as_tensor(n_present).unsqueeze(-1)
    obs = torch.where(mask.unsqueeze(-1), obs, torch.zeros(()))
    return obs, mask


def make_td(lead, **kw):
    obs, mask = random_observation(lead, **kw)
    return TensorDict({OBSERVATION_KEY: obs, INTRUDER_MASK_KEY: mask}, batch_size=lead[:-1])


@pytest.fixture(scope="module")
def ac():
    torch.manual_seed(0)
    spec, aspec = make_specs()
    return make_actor_critic(spec, aspec, **SMALL)


def value_and_logits(ac, obs, mask):
    td = TensorDict({OBSERVATION_KEY: obs, INTRUDER_MASK_KEY: mask}, batch_size=obs.shape[:-3])
    out = ac.operator(td)
    return out[VALUE_KEY], out[LOGITS_KEY]


# --------------------------------------------------------------------------- shapes / keys
@pytest.mark.parametrize("lead", [(4, 3), (2, 5, 3)], ids=["B,N", "B,T,N"])
def test_output_shapes(ac, lead):
    td = make_td(lead)
    with set_exploration_type(ExplorationType.RANDOM):
        out = ac.policy(td.clone())
    assert out[ACTION_KEY].shape == lead and out[ACTION_KEY].dtype == torch.int64
    assert set(out[ACTION_KEY].unique().tolist()) <= {0, 1, 2}
    assert out[LOG_PROB_KEY].shape == lead
    assert out[LOGITS_KEY].shape == (*lead, 3)
    value = ac.critic(td.clone())[VALUE_KEY]
    assert value.shape == (*lead, 1)
    lp = torch.log_softmax(out[LOGITS_KEY], -1).gather(-1, out[ACTION_KEY].unsqueeze(-1)).squeeze(-1)
    torch.testing.assert_close(out[LOG_PROB_KEY], lp)


def test_log_prob_key_is_what_clip_ppo_reads(ac):
    assert ac.policy.log_prob_keys == [LOG_PROB_KEY]
    assert ac.policy.dist_sample_keys == [ACTION_KEY]


def test_batched_equals_one_aircraft_at_a_time(ac):
    obs, mask = random_observation((3, 4))
    value, logits = value_and_logits(ac, obs, mask)
    for i in range(3):
        for j in range(4):
            v1, l1 = value_and_logits(ac, obs[i, j][None, None], mask[i, j][None, None])
            torch.testing.assert_close(v1[0, 0], value[i, j], atol=1e-5, rtol=1e-5)
            torch.testing.assert_close(l1[0, 0], logits[i, j], atol=1e-5, rtol=1e-5)


def test_deterministic_action_is_argmax(ac):
    td = make_td((4, 3))
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        out = ac.policy(td)
    assert torch.equal(out[ACTION_KEY], out[LOGITS_KEY].argmax(-1))


# --------------------------------------------------------------------------- normalisation
def test_normalize_rows_hand_computed():
    s = ObservationScales()
    row = torch.tensor([5000.0, 2500.0, math.pi / 2, 30.0, 1000.0, -2.57])
    expected = torch.tensor([0.5, 0.25, 1.0, 0.0, 1.0, 0.1, -1.0])
    torch.testing.assert_close(normalize_rows(row, s.position, s), expected, atol=1e-6, rtol=0)
    intr = torch.tensor([250.0, -500.0, math.pi, 20.0, 0.0, 2.57])
    expected = torch.tensor([0.5, -1.0, 0.0, -1.0, 0.0, 0.0, 1.0])
    torch.testing.assert_close(normalize_rows(intr, s.relative_position, s), expected, atol=1e-6, rtol=0)


def test_no_running_statistics(ac):
    assert list(ac.operator.buffers()) == []
    obs, mask = random_observation((4, 3))
    before = value_and_logits(ac, obs, mask)
    ac.operator.train()
    for _ in range(3):
        value_and_logits(ac, 100 * obs, mask)
    after = value_and_logits(ac, obs, mask)
    assert all(torch.equal(a, b) for a, b in zip(before, after))


# --------------------------------------------------------------------------- set structure
def test_permutation_invariance_over_intruders(ac):
    g = torch.Generator().manual_seed(1)
    obs, mask = random_observation((6, 3), generator=g, n_present=torch.randint(2, 6, (6, 3), generator=g))
    value, logits = value_and_logits(ac, obs, mask)
    perm = torch.tensor([0, 5, 3, 1, 4, 2])  # ownship stays row 0; rows and mask move together
    value_p, logits_p = value_and_logits(ac, obs[..., perm, :], mask[..., perm])
    torch.testing.assert_close(value_p, value, atol=1e-5, rtol=1e-5)
    torch.testing.assert_close(logits_p, logits, atol=1e-5, rtol=1e-5)
    # sanity: the intruders matter at all (so the test above can fail)
    value_0, _ = value_and_logits(ac, obs, mask & (torch.arange(6) == 0))
    assert not torch.allclose(value_0, value, atol=1e-5)


def test_padded_rows_do_not_change_output(ac):
    obs, mask = random_observation((5, 4))
    value, logits = value_and_logits(ac, obs, mask)
    junk = torch.randn(obs.shape) * 1e4
    junk[..., 0, 0] = float("nan")
    junk[..., -1, 3] = float("inf")
    pad = ~mask
    pad[..., 0] = False
    obs2 = torch.where(pad.unsqueeze(-1), junk, obs)
    value2, logits2 = value_and_logits(ac, obs2, mask)
    assert torch.equal(value2, value) and torch.equal(logits2, logits)


def test_padding_is_equivalent_to_fewer_intruder_slots(ac):
    """Same weights with m=2 slots on the first 2 rows == m=5 slots with rows 3..5 masked."""
    obs, mask = random_observation((4, 3), n_present=torch.randint(0, 3, (4, 3)))
    small = SUASEncoder(2, ac.encoder.config)
    small.load_state_dict(ac.encoder.state_dict())  # parameters do not depend on m
    torch.testing.assert_close(small(obs[..., :3, :], mask[..., :3]), ac.encoder(obs, mask))


def test_no_intruders_finite_and_equals_null_readout(ac):
    obs, mask = random_observation((3, 2), n_present=torch.zeros(3, 2, dtype=torch.long))
    obs[..., 1:, :] = torch.randn(3, 2, M_INTRUDERS, 6) * 1e3  # junk in every padded row
    value, logits = value_and_logits(ac, obs, mask)
    assert torch.isfinite(value).all() and torch.isfinite(logits).all()
    enc = ac.encoder
    emb = enc(obs, mask)
    h_own = enc.ownship_encoder(normalize_rows(obs[..., 0, :], enc.config.scales.position, enc.config.scales))
    att = enc.attention
    expected = torch.cat([h_own, att.out_proj(att.null_value).expand_as(h_own)], -1)
    torch.testing.assert_close(emb, expected)


def test_attention_matches_naive_per_head_loop():
    torch.manual_seed(3)
    att = MaskedAttentionPooling(8, 2)
    torch.nn.init.normal_(att.null_key)
    torch.nn.init.normal_(att.null_value)
    q_in, k_in = torch.randn(4, 8), torch.randn(4, 3, 8)
    mask = torch.tensor([[1, 1, 1], [1, 0, 1], [0, 0, 0], [0, 1, 0]], dtype=torch.bool)
    out = att(q_in, k_in, mask)
    wq, bq = att.q_proj.weight, att.q_proj.bias
    wk, wv = att.kv_proj.weight[:8], att.kv_proj.weight[8:]
    bk, bv = att.kv_proj.bias[:8], att.kv_proj.bias[8:]
    for i in range(4):
        q = wq @ q_in[i] + bq
        keys = [att.null_key] + [wk @ k_in[i, j] + bk for j in range(3) if mask[i, j]]
        vals = [att.null_value] + [wv @ k_in[i, j] + bv for j in range(3) if mask[i, j]]
        heads = []
        for h in range(2):
            sl = slice(4 * h, 4 * h + 4)
            scores = torch.stack([q[sl] @ k[sl] / 2.0 for k in keys])
            w = torch.softmax(scores, 0)
            heads.append(sum(wj * v[sl] for wj, v in zip(w, vals)))
        expected = att.out_proj.weight @ torch.cat(heads) + att.out_proj.bias
        torch.testing.assert_close(out[i], expected, atol=1e-5, rtol=1e-5)


def test_attention_packed_keys_equal_dense_keys():
    """``index=``: the present rows packed [P, E] give the dense layout's output."""
    torch.manual_seed(4)
    att = MaskedAttentionPooling(8, 2)
    torch.nn.init.normal_(att.null_value)
    q_in, k_in = torch.randn(4, 8), torch.randn(4, 3, 8)
    mask = torch.tensor([[1, 1, 1], [1, 0, 1], [0, 0, 0], [0, 1, 0]], dtype=torch.bool)
    index = mask.nonzero(as_tuple=True)
    assert torch.equal(att(q_in, k_in[index], mask, index), att(q_in, k_in, mask))


def test_encoder_gathers_present_rows_as_the_static_shape_path(ac, monkeypatch):
    """The encoder on the present intruder rows only (the default) gives the same embedding, bit for
    bit, and the same input gradient up to float32 rounding as the static-shape path that encodes
    every row (torch.export, vmap). The two backward passes sum the gradient in different orders, so
    its last bits may differ with the CPU's kernels (on an AVX2 machine: 49 of 1,080 entries, by at
    most 1.9e-9 against entries up to 0.45)."""
    import torchrl_suas.models.attention as attention

    obs, mask = random_observation((6, 5), generator=torch.Generator().manual_seed(9))
    weights = torch.linspace(-1, 1, ac.encoder.out_features)

    def embedding_and_grad():
        x = obs.clone().requires_grad_(True)
        emb = ac.encoder(x, mask)
        (grad,) = torch.autograd.grad((emb * weights).sum(), x)
        return emb.detach(), grad

    packed = embedding_and_grad()
    monkeypatch.setattr(attention, "static_shapes", lambda: True)
    dense = embedding_and_grad()
    assert 0 < int(mask[..., 1:].sum()) < mask[..., 1:].numel()
    assert torch.equal(packed[0], dense[0])
    torch.testing.assert_close(packed[1], dense[1], rtol=1.3e-6, atol=1e-8)
    assert torch.equal(packed[1][~mask], torch.zeros_like(packed[1][~mask]))  # padded rows: no gradient


def test_encoder_under_vmap_uses_static_shapes(ac):
    """TorchRL's GAE calls the critic under torch.vmap, where nonzero() has no batching rule."""
    obs, mask = random_observation((3, 2, 4))
    batched = torch.vmap(ac.encoder, in_dims=(0, 0))(obs, mask)
    torch.testing.assert_close(batched, ac.encoder(obs, mask))


# --------------------------------------------------------------------------- gradients
def test_value_gradient_wrt_physical_observation(ac):
    n_present = torch.tensor([[0, 1, 5], [3, 0, 2]])
    obs, mask = random_observation((2, 3), n_present=n_present)
    obs.requires_grad_(True)
    value, _ = value_and_logits(ac, obs, mask)
    assert torch.isfinite(value).all()
    (grad,) = torch.autograd.grad(value.sum(), obs)
    assert torch.isfinite(grad).all()
    assert (grad[..., 0, :].abs().sum(-1) > 0).all()  # every ownship row, incl. no-intruder aircraft
    real = mask.clone()
    real[..., 0] = False
    assert (grad[real].abs().sum(-1) > 0).all()  # each real intruder row
    assert torch.equal(grad[~mask], torch.zeros_like(grad[~mask]))  # padded rows: exactly 0


def test_value_gradient_matches_finite_differences():
    torch.manual_seed(0)
    spec, aspec = make_specs()
    ac64 = make_actor_critic(spec, aspec, hidden=8, heads=2)
    ac64.operator.double()
    obs, mask = random_observation((1, 2), n_present=torch.tensor([[0, 3]]))
    obs = obs.double().requires_grad_(True)

    def v(x):
        td = TensorDict({OBSERVATION_KEY: x, INTRUDER_MASK_KEY: mask}, batch_size=[1])
        return ac64.critic(td)[VALUE_KEY]

    # gradcheck over real entries only (padded rows are a constant function)
    assert torch.autograd.gradcheck(lambda x: v(torch.where(mask.unsqueeze(-1), x, obs.detach())), (obs,))


# --------------------------------------------------------------------------- sharing
def test_actor_and_critic_share_encoder_parameters(ac):
    enc_ids = {id(p) for p in ac.encoder.parameters()}
    policy_ids = {id(p) for p in ac.policy.parameters()}
    critic_ids = {id(p) for p in ac.critic.parameters()}
    assert enc_ids and enc_ids == policy_ids & critic_ids
    assert ac.policy.module[0] is ac.critic.module[0] is ac.operator.module[0]
    op_params = {id(p) for p in ac.operator.parameters()}
    assert op_params == policy_ids | critic_ids


def test_clip_ppo_loss_trains_one_shared_encoder(ac):
    from torchrl.objectives import ClipPPOLoss, ValueEstimators

    loss = ClipPPOLoss(ac.policy, ac.critic, entropy_coeff=0.1, critic_coeff=0.5, normalize_advantage=False)
    loss.set_keys(reward=("agents", "reward"), action=ACTION_KEY, value=VALUE_KEY,
                  done=("agents", "done"), terminated=("agents", "terminated"))
    loss.make_value_estimator(ValueEstimators.GAE, gamma=0.99, lmbda=0.95)
    lead = (2, 4, 3)  # B, T, N
    td = make_td(lead)
    nxt = make_td(lead, generator=torch.Generator().manual_seed(5))
    for key in ("reward", "done", "terminated"):
        nxt["agents", key] = torch.zeros(*lead, 1, dtype=torch.float32 if key == "reward" else torch.bool)
    nxt["agents", "reward"].normal_()
    td["next"] = nxt
    td.names = [None, "time"]
    with torch.no_grad(), set_exploration_type(ExplorationType.RANDOM):
        ac.policy(td)
        loss.value_estimator(td, params=loss.critic_network_params, target_params=loss.target_critic_network_params)
    out = loss(td)
    n_unique = len({id(p) for p in loss.parameters()})
    assert n_unique == len(list(ac.operator.parameters()))  # the encoder is not duplicated
    total = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"]
    ac.operator.zero_grad()
    total.backward()
    grads = [p.grad for p in ac.encoder.parameters()]
    assert all(g is not None and torch.isfinite(g).all() and g.abs().sum() > 0 for g in grads)


# --------------------------------------------------------------------------- config / specs
@pytest.mark.parametrize(
    "kwargs, field",
    [({"hidden": 0}, "hidden"), ({"hidden": 10, "heads": 4}, "heads"), ({"encoder_layers": 0}, "encoder_layers"),
     ({"negative_slope": -1.0}, "negative_slope"), ({"head_layers": 1.5}, "head_layers")],
)
def test_config_validation_names_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        SUASActorCriticConfig(**kwargs)


def test_config_round_trip_and_unknown_fields():
    cfg = SUASActorCriticConfig(hidden=32, heads=4, scales=ObservationScales(speed=5.0))
    assert SUASActorCriticConfig.from_dict(cfg.to_dict()) == cfg
    with pytest.raises(ValueError, match="bogus"):
        SUASActorCriticConfig.from_dict({"bogus": 1})
    with pytest.raises(ValueError, match="speed"):
        ObservationScales(speed=0.0)
    spec, aspec = make_specs()
    with pytest.raises(ValueError, match="hiden"):
        make_actor_critic(spec, aspec, hiden=8)


def test_builder_reads_m_from_spec_and_rejects_bad_specs():
    spec, aspec = make_specs(m=3)
    ac3 = make_actor_critic(spec, aspec, **SMALL)
    assert ac3.n_intruders == 3 and ac3.n_actions == 3
    assert ac3.metadata()["config"]["hidden"] == 16
    out = ac3.critic(make_td((2, 3), m=3))
    assert out[VALUE_KEY].shape == (2, 3, 1)
    bad = Composite(agents=Composite(observation=Unbounded(shape=(2, 3, 6, 5)), shape=(2, 3)), shape=(2,))
    with pytest.raises(ValueError, match="observation spec"):
        make_actor_critic(bad, aspec)
    with pytest.raises(ValueError, match="intruder_mask"):
        obs, mask = random_observation((2, 3))
        SUASEncoder(M_INTRUDERS, SUASActorCriticConfig(**SMALL))(obs, mask[..., 1:])


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
def test_cuda_device():
    spec, aspec = make_specs()
    ac_cuda = make_actor_critic(spec, aspec, device="cuda", **SMALL)
    td = make_td((2, 3)).to("cuda")
    out = ac_cuda.critic(ac_cuda.policy(td))
    assert out[VALUE_KEY].device.type == "cuda" and torch.isfinite(out[VALUE_KEY]).all()


def test_real_env_rollout():
    env = AirspaceEnv(batch_size=[2], seed=0)
    ac_env = make_actor_critic(env, **SMALL)
    assert ac_env.n_intruders == env.observation_spec[OBSERVATION_KEY].shape[-2] - 1
    with set_exploration_type(ExplorationType.RANDOM):
        td = ac_env.policy(env.reset())
        assert td[ACTION_KEY].shape == env.full_action_spec[ACTION_KEY].shape
        rollout = env.rollout(20, ac_env.policy, break_when_any_done=False)
    rollout = ac_env.critic(rollout)
    assert rollout[VALUE_KEY].shape == (2, 20, env.full_action_spec[ACTION_KEY].shape[-1], 1)
    assert torch.isfinite(rollout[VALUE_KEY]).all() and torch.isfinite(rollout[LOGITS_KEY]).all()
