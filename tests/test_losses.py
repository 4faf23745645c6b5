"""RobustClipPPOLoss: eq:inv_kl, eq:anchor_kl, eq:full_actor_loss against hand computations."""

import math

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import NormalParamExtractor, TensorDictModule
from torch import nn
from torchrl.modules import ProbabilisticActor
from torchrl.objectives import ClipPPOLoss

from torchrl_suas.losses import RobustClipPPOLoss

OBS, CLEAN, ADV = "observation", "observation_clean", "observation_adv"


def categorical_actor(weight: torch.Tensor) -> ProbabilisticActor:
    """logits = obs @ W (no bias): a policy whose distribution we can compute by hand."""
    lin = nn.Linear(weight.shape[1], weight.shape[0], bias=False)
    with torch.no_grad():
        lin.weight.copy_(weight)
    module = TensorDictModule(lin, in_keys=[OBS], out_keys=["logits"])
    return ProbabilisticActor(module, in_keys=["logits"], distribution_class=torch.distributions.Categorical,
                              return_log_prob=True)


def critic(in_features: int) -> TensorDictModule:
    torch.manual_seed(0)
    return TensorDictModule(nn.Linear(in_features, 1), in_keys=[OBS], out_keys=["state_value"])


def batch(clean, adv, observed=None, mask=None):
    n = clean.shape[0]
    observed = clean if observed is None else observed
    td = TensorDict({OBS: observed, CLEAN: clean, ADV: adv, "action": torch.zeros(n, dtype=torch.long),
                     "action_log_prob": torch.full((n,), -math.log(3.0)),
                     "advantage": torch.linspace(-1, 1, n)[:, None], "value_target": torch.ones(n, 1)}, [n])
    if mask is not None:
        td.set("mask", mask)
    return td


def kl_by_hand(logits_p, logits_q):
    p, q = logits_p.softmax(-1), logits_q.softmax(-1)
    return (p * (p.log() - q.log())).sum(-1)


W = torch.tensor([[1.0, 0.0], [0.0, 1.0], [0.5, -0.5]])
W_TEACHER = torch.tensor([[0.0, 1.0], [1.0, 0.0], [0.0, 0.0]])
CLEAN_OBS = torch.tensor([[1.0, 2.0], [0.0, -1.0], [3.0, 0.5]])
ADV_OBS = CLEAN_OBS + torch.tensor([[0.5, -0.5], [-0.2, 0.1], [0.0, 1.0]])


def robust(actor, value, teacher, **kw):
    loss = RobustClipPPOLoss(actor, value, teacher, **kw)
    loss.set_keys(observation=OBS, observation_clean=CLEAN, observation_adv=ADV, teacher_logits="teacher_logits")
    return loss


def make_loss(lambda_inv=0.01, lambda_anchor=0.01, **kw):
    return robust(categorical_actor(W), critic(2), categorical_actor(W_TEACHER),
                  lambda_inv=lambda_inv, lambda_anchor=lambda_anchor, **kw)


def test_kl_terms_match_hand_computation():
    loss = make_loss(lambda_inv=0.3, lambda_anchor=0.7)
    out = loss(batch(CLEAN_OBS, ADV_OBS))
    inv = kl_by_hand(CLEAN_OBS @ W.T, ADV_OBS @ W.T)  # KL(pi(.|S) || pi(.|Xi))
    anchor = kl_by_hand(CLEAN_OBS @ W_TEACHER.T, CLEAN_OBS @ W.T)  # KL(pi_bar(.|S) || pi(.|S))
    assert out["kl_inv"].item() == pytest.approx(inv.mean().item(), rel=1e-5)
    assert out["kl_anchor"].item() == pytest.approx(anchor.mean().item(), rel=1e-5)
    assert out["loss_inv"].item() == pytest.approx(0.3 * inv.mean().item(), rel=1e-5)
    assert out["loss_anchor"].item() == pytest.approx(0.7 * anchor.mean().item(), rel=1e-5)
    # first sample by hand: logits W S = (1, 2, -0.5) vs W Xi = (1.5, 1.5, 0)
    p = torch.tensor([1.0, 2.0, -0.5]).softmax(0)
    q = torch.tensor([1.5, 1.5, 0.0]).softmax(0)
    assert inv[0].item() == pytest.approx(float((p * (p / q).log()).sum()), rel=1e-6)


def test_kl_direction_is_the_papers():
    loss = make_loss(lambda_inv=1.0, lambda_anchor=1.0)
    out = loss(batch(CLEAN_OBS, ADV_OBS))
    reverse = kl_by_hand(CLEAN_OBS @ W.T, CLEAN_OBS @ W_TEACHER.T).mean()  # KL(pi || pi_bar): wrong direction
    assert out["kl_anchor"].item() != pytest.approx(reverse.item(), rel=1e-3)


def test_total_loss_is_sum_of_loss_entries_and_masked():
    mask = torch.tensor([True, False, True])
    loss = make_loss(lambda_inv=0.5, lambda_anchor=0.25)
    loss.loss_mask_key = "mask"
    td = batch(CLEAN_OBS, ADV_OBS, mask=mask)
    out = loss(td)
    inv = kl_by_hand(CLEAN_OBS @ W.T, ADV_OBS @ W.T)[mask].mean()
    assert out["kl_inv"].item() == pytest.approx(inv.item(), rel=1e-5)
    # padded rows can hold garbage without changing anything
    td2 = td.clone()
    td2[1] = td2[1].apply(lambda x: torch.full_like(x, 1e6) if x.is_floating_point() else x)
    out2 = loss(td2)
    for key in ("loss_objective", "loss_critic", "loss_inv", "loss_anchor"):
        assert out2[key].item() == pytest.approx(out[key].item(), rel=1e-6)
    total = sum(v for k, v in out.items() if k.startswith("loss_"))
    manual = out["loss_objective"] + out["loss_critic"] + out["loss_entropy"] + 0.5 * out["kl_inv"] + 0.25 * out["kl_anchor"]
    assert total.item() == pytest.approx(manual.item(), rel=1e-6)


def test_lambda_zero_equals_clip_ppo():
    td = batch(CLEAN_OBS, ADV_OBS)
    robust = make_loss(lambda_inv=0.0, lambda_anchor=0.0)
    clip = ClipPPOLoss(categorical_actor(W), critic(2))
    out_r, out_c = robust(td.clone()), clip(td.clone())
    for key in out_c.keys():
        torch.testing.assert_close(out_r[key], out_c[key], msg=key)
    total_r = sum(v for k, v in out_r.items() if k.startswith("loss_"))
    total_c = sum(v for k, v in out_c.items() if k.startswith("loss_"))
    assert total_r.item() == total_c.item()


def test_teacher_is_frozen_and_not_a_parameter():
    teacher = categorical_actor(W_TEACHER)
    loss = robust(categorical_actor(W), critic(2), teacher)
    teacher_ptrs = {p.data_ptr() for p in teacher.parameters()}
    assert not teacher_ptrs & {p.data_ptr() for p in loss.parameters()}
    before = [b.clone() for n, b in loss.named_buffers() if n.startswith("_teacher")]
    assert len(before) == 1
    opt = torch.optim.SGD(loss.parameters(), lr=1.0)
    total = sum(v for k, v in loss(batch(CLEAN_OBS, ADV_OBS)).items() if k.startswith("loss_"))
    total.backward()
    opt.step()
    after = [b for n, b in loss.named_buffers() if n.startswith("_teacher")]
    assert all(torch.equal(a, b) for a, b in zip(before, after))
    assert all(not b.requires_grad for b in after)
    assert torch.equal(teacher.module[0].module.weight, W_TEACHER)
    moved = loss.to(torch.float64)
    assert all(b.dtype == torch.float64 for n, b in moved.named_buffers() if n.startswith("_teacher"))


def _descend(loss, term: str, steps=20, lr=0.5):
    opt = torch.optim.SGD(loss.parameters(), lr=lr)
    td = batch(CLEAN_OBS, ADV_OBS)
    first = loss(td)[term].item()
    for _ in range(steps):
        opt.zero_grad()
        loss(td)[f"loss_{term[3:]}"].backward()
        opt.step()
    return first, loss(td)[term].item()


def test_anchor_gradient_moves_policy_toward_teacher():
    first, last = _descend(make_loss(lambda_inv=0.0, lambda_anchor=1.0), "kl_anchor")
    assert last < 0.5 * first


def test_invariance_gradient_reduces_clean_adversarial_kl():
    first, last = _descend(make_loss(lambda_inv=1.0, lambda_anchor=0.0), "kl_inv")
    assert last < 0.5 * first


def test_invariance_clean_side_gradient_option():
    assert make_loss().inv_grad_through_clean  # default: the full gradient of eq:inv_kl
    for through_clean, expect_grad in ((False, False), (True, True)):
        loss = make_loss(lambda_inv=1.0, lambda_anchor=0.0, inv_grad_through_clean=through_clean)
        td = batch(CLEAN_OBS, torch.zeros_like(ADV_OBS))  # adv obs 0: d/dW of pi(.|Xi) vanishes
        loss(td)["loss_inv"].backward()
        grad = loss.actor_network_params.flatten_keys().get("module.0.module.weight").grad
        has = grad is not None and grad.abs().sum() > 0
        assert has == expect_grad


def test_continuous_actor_with_normal_distribution():
    torch.manual_seed(0)
    net = nn.Sequential(nn.Linear(2, 2), NormalParamExtractor())
    module = TensorDictModule(net, in_keys=[OBS], out_keys=["loc", "scale"])
    actor = ProbabilisticActor(module, in_keys=["loc", "scale"], distribution_class=torch.distributions.Normal,
                               return_log_prob=True)
    teacher = ProbabilisticActor(TensorDictModule(nn.Sequential(nn.Linear(2, 2), NormalParamExtractor()),
                                                  in_keys=[OBS], out_keys=["loc", "scale"]),
                                 in_keys=["loc", "scale"], distribution_class=torch.distributions.Normal)
    loss = robust(actor, critic(2), teacher)
    td = batch(CLEAN_OBS, ADV_OBS)
    td.set("action", torch.zeros(3, 1))
    td.set("action_log_prob", torch.zeros(3, 1))
    out = loss(td)
    with torch.no_grad():
        loc_s, scale_s = net(CLEAN_OBS)
        loc_x, scale_x = net(ADV_OBS)
    expect = torch.distributions.kl_divergence(torch.distributions.Normal(loc_s, scale_s),
                                               torch.distributions.Normal(loc_x, scale_x)).mean()
    assert out["kl_inv"].item() == pytest.approx(expect.item(), rel=1e-5)
    assert torch.isfinite(out["loss_anchor"])


@pytest.mark.parametrize("kwargs, match", [(dict(lambda_inv=-1.0), "lambda_inv"),
                                           (dict(lambda_anchor=float("nan")), "lambda_anchor")])
def test_bad_coefficients(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make_loss(**kwargs)


def test_missing_teacher_or_keys_are_clear_errors():
    with pytest.raises(ValueError, match="teacher_actor"):
        RobustClipPPOLoss(categorical_actor(W), critic(2), None)
    loss = make_loss()
    td = batch(CLEAN_OBS, ADV_OBS).exclude(ADV)
    with pytest.raises(KeyError, match="observation_adv"):
        loss(td)


def test_the_observation_key_follows_the_actor():
    # the actor reads the root "observation": with only the clean/adversarial keys set, the loss
    # takes the actor's key instead of the default ("agents", "observation") and L_inv is not 0
    loss = RobustClipPPOLoss(categorical_actor(W), critic(2), categorical_actor(W_TEACHER))
    assert loss.tensor_keys.observation == OBS
    loss.set_keys(observation_clean=CLEAN, observation_adv=ADV)
    out = loss(batch(CLEAN_OBS, ADV_OBS))
    assert float(out["kl_inv"]) == pytest.approx(float(kl_by_hand(CLEAN_OBS @ W.T, ADV_OBS @ W.T).mean()), rel=1e-5)
    with pytest.raises(ValueError, match=r"observation='pixels' is not among the actor's in_keys"):
        loss.set_keys(observation="pixels")


def test_an_actor_without_an_observation_like_key_is_refused():
    lin = nn.Linear(2, 3, bias=False)
    actor = ProbabilisticActor(TensorDictModule(lin, in_keys=["state"], out_keys=["logits"]), in_keys=["logits"],
                               distribution_class=torch.distributions.Categorical, return_log_prob=True)
    with pytest.raises(ValueError, match=r"observation key .* is not among the actor's in_keys"):
        RobustClipPPOLoss(actor, critic(2), None, lambda_anchor=0.0)


@pytest.mark.parametrize("missing", [CLEAN, ADV])
def test_missing_clean_or_adversarial_observation_names_the_key_and_the_transform(missing):
    loss = make_loss()
    td = batch(CLEAN_OBS, ADV_OBS).exclude(missing)
    td.set("corrupted", torch.tensor([True, False, True]))
    loss.set_keys(corrupted="corrupted")
    with pytest.raises(KeyError, match=f"'{missing}' is not in the batch; GPSSpoofTransform writes it"):
        loss(td)


def test_robust_loss_on_vmas_with_gps_spoof_transform():
    """The README example: GPSSpoofTransform on VMAS navigation, then RobustClipPPOLoss on its data."""
    vmas = pytest.importorskip("torchrl.envs.libs.vmas")
    from torchrl.envs import TransformedEnv

    from torchrl_suas.transforms import GPSSpoofTransform

    obs_key, logits_key, action_key = ("agents", "observation"), ("agents", "logits"), ("agents", "action")
    base = vmas.VmasEnv("navigation", num_envs=4, continuous_actions=False, n_agents=2, seed=0)
    obs_dim = base.observation_spec[obs_key].shape[-1]
    n_actions = base.full_action_spec[action_key].space.n

    def actor(seed):
        torch.manual_seed(seed)
        net = TensorDictModule(nn.Linear(obs_dim, n_actions), in_keys=[obs_key], out_keys=[logits_key])
        return ProbabilisticActor(net, in_keys={"logits": logits_key}, out_keys=[action_key],
                                  distribution_class=torch.distributions.Categorical, return_log_prob=True)

    value = TensorDictModule(nn.Linear(obs_dim, 1), in_keys=[obs_key], out_keys=[("agents", "state_value")])
    env = TransformedEnv(base, GPSSpoofTransform(nn.Sequential(nn.Linear(obs_dim, 16), nn.Tanh(), nn.Linear(16, 1)),
                                                 kappa=0.05, corruption_prob=0.5, seed=0))
    policy = actor(1)
    with torch.no_grad():
        data = env.rollout(8, policy)
    agents = data.get("agents").reshape(-1).to_tensordict()  # [envs * steps * agents]
    rows = TensorDict({"agents": agents}, batch_size=agents.shape)
    rows.set(("agents", "advantage"), torch.randn(*rows.shape, 1))
    rows.set(("agents", "value_target"), torch.randn(*rows.shape, 1))
    loss = RobustClipPPOLoss(policy, value, actor(2), lambda_inv=1.0, lambda_anchor=1.0)
    loss.set_keys(action=action_key, sample_log_prob=("agents", "action_log_prob"), value=("agents", "state_value"),
                  advantage=("agents", "advantage"), value_target=("agents", "value_target"))
    out = loss(rows)
    assert out["kl_inv"] > 0 and out["kl_anchor"] > 0  # corrupted obs and a different teacher
    total = sum(v for k, v in out.items() if k.startswith("loss_"))
    total.backward()
    assert all(torch.isfinite(p.grad).all() for p in loss.parameters() if p.grad is not None)


def test_reusing_the_observed_distribution_gives_the_same_loss_and_gradient():
    """With the corrupted flag, pi(.|tilde S) is reused (one actor pass fewer): same values, same grads."""
    flag = torch.tensor([[True], [False], [True]])
    observed = torch.where(flag, ADV_OBS, CLEAN_OBS)
    grads = []
    for with_flag in (True, False):
        loss = make_loss(lambda_inv=0.7, lambda_anchor=0.3)
        loss.set_keys(corrupted="corrupted")
        td = batch(CLEAN_OBS, ADV_OBS, observed=observed)
        if with_flag:
            td.set("corrupted", flag)
        out = loss(td)
        sum(v for k, v in out.items() if k.startswith("loss_")).backward()
        grads.append((out["kl_inv"].item(), out["kl_anchor"].item(),
                      [p.grad.clone() for p in loss.parameters() if p.grad is not None]))
    (inv_a, anc_a, g_a), (inv_b, anc_b, g_b) = grads
    assert inv_a == pytest.approx(inv_b, rel=1e-6) and anc_a == pytest.approx(anc_b, rel=1e-6)
    assert inv_a == pytest.approx(kl_by_hand(CLEAN_OBS @ W.T, ADV_OBS @ W.T).mean().item(), rel=1e-5)
    for a, b in zip(g_a, g_b):
        torch.testing.assert_close(a, b)


def test_cached_teacher_logits_give_the_same_loss_and_gradient():
    """add_teacher_logits caches pi_bar(.|S) once per batch; the loss then reads it instead of
    evaluating the teacher, with the same eq:anchor_kl (hand-computed) and the same gradient."""
    loss = make_loss(lambda_inv=0.3, lambda_anchor=0.7)
    td = batch(CLEAN_OBS, ADV_OBS)
    cached = loss.add_teacher_logits(td.clone())
    assert torch.allclose(cached["teacher_logits"], (CLEAN_OBS @ W_TEACHER.T).log_softmax(-1))
    results = []
    for data in (td, cached):
        loss.zero_grad()
        out = loss(data)
        sum(v for k, v in out.items() if k.startswith("loss_")).backward()
        results.append((out["kl_anchor"].item(), [p.grad.clone() for p in loss.parameters() if p.grad is not None]))
    anchor = kl_by_hand(CLEAN_OBS @ W_TEACHER.T, CLEAN_OBS @ W.T).mean().item()
    assert results[0][0] == pytest.approx(anchor, rel=1e-6) and results[1][0] == pytest.approx(anchor, rel=1e-6)
    for a, b in zip(results[0][1], results[1][1]):
        assert torch.allclose(a, b, atol=1e-7)
    # the cache is what is read: a different cached teacher changes the anchor term
    cached["teacher_logits"] = torch.zeros_like(cached["teacher_logits"])
    uniform = kl_by_hand(torch.zeros(3, 3), CLEAN_OBS @ W.T).mean().item()
    assert loss(cached)["kl_anchor"].item() == pytest.approx(uniform, rel=1e-6)
