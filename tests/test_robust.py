"""Tests of the phase-2 robust-PPO recipe (torchrl_suas.recipes.robust): curriculum, warm start, resume, robust loss."""

from __future__ import annotations

import copy
import math
import shutil
from pathlib import Path

import pytest
import torch

from torchrl_suas.losses import RobustClipPPOLoss
from torchrl_suas.recipes.robust import run
from torchrl_suas.training import CurriculumHook, RobustConfig, TrainHook, curriculum_value
from torchrl_suas.training.builders import load_teacher, make_env
from torchrl_suas.training.phases import train_robust
from torchrl_suas.transforms import airspace_kappa, airspace_spoof_transform
from torchrl_suas.recipes.train import TrainConfig
from torchrl_suas.recipes.train import run as train_run
from torchrl_suas.runs.config import ConfigError, parse_config

from tiny import TINY, assert_state_equal, model_state


@pytest.fixture(scope="module")
def teacher(tmp_path_factory):
    """A tiny phase-1 run (2 iterations): the teacher's run folder."""
    tmp = tmp_path_factory.mktemp("teacher")
    out = train_run(parse_config(TrainConfig, [f"run_dir={tmp / 'nominal'}", *TINY, "max_iterations=2"]))
    assert out["iteration"] == 2
    return Path(out["run_dir"])


def robust_cfg(tmp_path, name, teacher, *extra):
    return parse_config(RobustConfig, [f"run_dir={tmp_path / name}", *TINY, f"teacher={teacher}", *extra])


def scalars(run_dir, name):
    """``[(step, value), ...]`` of the CSV log ``name`` (e.g. ``train/corruption_prob``) of a run."""
    files = list(Path(run_dir).glob(f"logs/*/scalars/{name}.csv"))
    assert len(files) == 1, f"{name}: {files}"
    rows = [line.split(",") for line in files[0].read_text().splitlines() if line]
    return [(int(float(step)), float(value)) for step, value in rows]


def f32(values):
    """``values`` as logged: the transform holds ``corruption_prob`` as a float32 tensor."""
    return [float(torch.tensor(float(v), dtype=torch.float32)) for v in values]


# ------------------------------------------------------------------------------------ curriculum
def test_staged_curriculum_walks_the_list_in_equal_shares_of_the_budget(teacher, tmp_path):
    values = [0.0, 0.5, 1.0]
    budget = 1500  # ~6 iterations of this scenario (~200 and ~320 active-aircraft transitions in turn)
    cfg = robust_cfg(tmp_path, "staged", teacher, "curriculum=[0.0,0.5,1.0]", f"total_agent_transitions={budget}",
                     "max_iterations=20")  # a safety cap only: the budget ends the run
    # hand-computed: shares [0, 500), [500, 1000), [1000, 1500] of the budget; the iteration is ignored
    for transitions, expected in [(0, 0.0), (499, 0.0), (500, 0.5), (999, 0.5), (1000, 1.0), (1499, 1.0),
                                  (1500, 1.0), (10**9, 1.0)]:
        for iteration in (0, 7):
            assert curriculum_value(cfg, transitions, iteration) == expected, (transitions, iteration)
    paper = parse_config(RobustConfig, [*TINY, f"teacher={teacher}"])  # the paper's 6 values over 2e6
    assert paper.total_agent_transitions == 2_000_000 and paper.curriculum_mode == "staged"
    assert [curriculum_value(paper, t, 0) for t in (0, 333_333, 333_334, 1_000_000, 1_999_999)] == \
        [0.0, 0.0, 0.05, 0.25, 0.5]

    out = run(cfg)
    assert out["agent_transitions"] >= budget and out["iteration"] < 20  # stopped by the budget
    logged = scalars(out["run_dir"], "train/corruption_prob")
    steps = [step for step, _ in scalars(out["run_dir"], "train/agent_transitions")]
    assert [step for step, _ in logged] == steps and len(logged) == out["iteration"]
    # each iteration's R is the share of the budget spent *before* it (integer arithmetic)
    before = [0] + steps[:-1]
    assert [r for _, r in logged] == [values[min(b * len(values) // budget, len(values) - 1)] for b in before]
    seq = [r for _, r in logged]
    assert seq == sorted(seq) and set(seq) == set(values)  # every stage reached, in order


def test_sampled_curriculum_is_a_function_of_seed_and_iteration(teacher, tmp_path):
    values = [round(0.1 * k, 1) for k in range(10)]
    cur = f"curriculum=[{','.join(map(str, values))}]"
    cfg = robust_cfg(tmp_path, "sampled", teacher, cur, "curriculum_mode=sampled", "max_iterations=4")

    def sequence(c, n=30, transitions=0):
        return [curriculum_value(c, transitions, i) for i in range(n)]

    ref = sequence(cfg)
    assert set(ref) <= set(values) and len(set(ref)) >= 3  # draws from the list, not one stage
    again = robust_cfg(tmp_path, "unused", teacher, cur, "curriculum_mode=sampled")
    assert sequence(again) == ref  # same seed, same sequence (a fresh config object)
    # only (seed, iteration) matter: not the counters, the budget, the run folder or the scenario size
    other = robust_cfg(tmp_path, "unused2", teacher, cur, "curriculum_mode=sampled",
                       "total_agent_transitions=1000", "num_envs=4", "max_iterations=3")
    assert sequence(other, transitions=0) == ref and sequence(cfg, transitions=10**7) == ref
    # 30 independent draws from 10 values: the chance that two seeds give the same sequence is 1e-30
    seed1 = robust_cfg(tmp_path, "unused3", teacher, cur, "curriculum_mode=sampled", "seed=1")
    assert sequence(seed1) != ref and set(sequence(seed1)) <= set(values)

    out = run(cfg)
    logged = [r for _, r in scalars(out["run_dir"], "train/corruption_prob")]
    assert logged == f32(ref[:4])  # the run used the draws of iterations 0..3


# ------------------------------------------------------------------------------------ warm start
def _initial_weights(monkeypatch):
    """Record the model's weights when the first iteration starts (before any update)."""
    seen = []
    original = CurriculumHook.on_iteration_start

    def spy(self, ctx):
        if ctx.state.iteration == 0:
            seen.append({k: v.detach().clone() for k, v in ctx.ac.operator.state_dict().items()})
        return original(self, ctx)

    monkeypatch.setattr(CurriculumHook, "on_iteration_start", spy)
    return seen


def test_warm_start_copies_the_teacher_and_cold_start_does_not(teacher, tmp_path, monkeypatch):
    teacher_weights = model_state(teacher / "checkpoints" / "latest.pt")["model"]
    seen = _initial_weights(monkeypatch)
    warm = run(robust_cfg(tmp_path, "warm", teacher, "warm_start=true", "max_iterations=1", "logger.backend=none"))
    cold = run(robust_cfg(tmp_path, "cold", teacher, "warm_start=false", "max_iterations=1", "logger.backend=none"))
    assert len(seen) == 2
    warm_init, cold_init = seen
    assert_state_equal(warm_init, teacher_weights)
    assert warm_init.keys() == cold_init.keys()
    differing = [k for k in teacher_weights if not torch.equal(cold_init[k], teacher_weights[k])]
    weights = [k for k in teacher_weights if k.endswith("weight")]
    assert set(weights) <= set(differing)  # every weight matrix freshly initialised
    # and the warm run did train from there: its final weights moved away from the teacher's
    final = model_state(warm["checkpoint"])["model"]
    assert any(not torch.equal(final[k], teacher_weights[k]) for k in teacher_weights)
    assert cold["iteration"] == warm["iteration"] == 1


def test_warm_start_with_another_architecture_is_a_config_error(teacher, tmp_path):
    with pytest.raises(ConfigError, match=r"warm_start.*model\.hidden"):
        robust_cfg(tmp_path, "never", teacher, "warm_start=true", "model.hidden=32")
    assert not (tmp_path / "never").exists()
    # a fresh (cold) start may use another architecture than the teacher's
    cfg = robust_cfg(tmp_path, "never", teacher, "warm_start=false", "model.hidden=32")
    assert cfg.model_config().hidden == 32


# ------------------------------------------------------------------------------------ adversary
class _CaptureBatches(TrainHook):
    """Each raw batch, a copy of the learner's ``network`` (``critic`` or ``policy``) that was live
    while it was collected, and whose network of that kind the transform's attack held: ``"learner"``,
    ``"other"`` (the teacher's) or ``None`` (an attack reading none)."""

    def __init__(self, network="critic"):
        self.network, self.batches = network, []

    def on_batch(self, ctx, data):
        live = getattr(ctx.ac, self.network)
        attacked = getattr(ctx.env.transform.attack, self.network, None)
        held = "learner" if attacked is live else "other" if attacked is not None else None
        self.batches.append((data.clone(), copy.deepcopy(live), held))


@pytest.mark.parametrize("target", ["teacher", "policy_critic"])
def test_the_training_adversary_differentiates_the_chosen_critic(teacher, tmp_path, target):
    """Xi of every collected row is the first-order attack (eq:first_order_adversarial_state) on the
    frozen teacher critic (the paper), or on the critic being trained as it was when the env emitted
    that observation: a batch's first step is the last observation of the previous collection."""
    spy = _CaptureBatches()
    cfg = robust_cfg(tmp_path, target, teacher, "curriculum=[1.0]", "max_iterations=3", f"attack_target={target}")
    train_robust(cfg, hooks=[spy])
    critics = [load_teacher(cfg, make_env(cfg, 1)).critic] * 3 if target == "teacher" else [c for _, c, _ in spy.batches]
    assert len(spy.batches) == 3

    def xi(critic, data):
        return airspace_spoof_transform(critic, kappa=cfg.training_kappa()).adversarial_observation(data)

    for i, (data, _, _) in enumerate(spy.batches):
        adv = data.get(("agents", "observation_adv"))
        expected = xi(critics[i], data)
        torch.testing.assert_close(adv[:, 1:], expected[:, 1:], rtol=0, atol=1e-5)
        torch.testing.assert_close(adv[:, :1], xi(critics[max(i - 1, 0)], data)[:, :1], rtol=0, atol=1e-5)
        if i and target == "policy_critic":  # the previous collection's critic gives other Xi
            assert not torch.equal(xi(critics[i - 1], data)[:, 1:], adv[:, 1:]), i
    if target == "policy_critic":  # a cold start: the trained critic is not the teacher's
        teacher_xi = xi(load_teacher(cfg, make_env(cfg, 1)).critic, spy.batches[0][0])
        assert not torch.equal(teacher_xi, spy.batches[0][0].get(("agents", "observation_adv")))


def test_kappa_scale_trains_against_the_scaled_box(teacher, tmp_path):
    """``kappa_scale=1.5``: every collected Xi is ``S - 1.5 kappa sign(grad V_teacher(S))``
    (hand-computed box: 90 m on x, y and d_g, 7.5 deg, 3 m/s), and the default is the paper's box."""
    cfg = robust_cfg(tmp_path, "k15", teacher, "curriculum=[1.0]", "max_iterations=1", "kappa_scale=1.5")
    assert torch.equal(robust_cfg(tmp_path, "k1", teacher).training_kappa(), airspace_kappa())  # the paper's box
    spy = _CaptureBatches()
    train_robust(cfg, hooks=[spy])
    critic = load_teacher(cfg, make_env(cfg, 1)).critic
    box = torch.tensor([90.0, 90.0, math.radians(7.5), 3.0, 90.0, 0.0])
    torch.testing.assert_close(cfg.training_kappa(), box)
    data = spy.batches[0][0]
    adv, clean = data.get(("agents", "observation_adv")), data.get(("agents", "observation_clean"))
    expected = airspace_spoof_transform(critic, kappa=box).adversarial_observation(data)
    torch.testing.assert_close(adv[:, 1:], expected[:, 1:], rtol=0, atol=1e-4)
    moved = (adv - clean).abs()
    assert bool((moved <= box + 1e-3).all()) and float(moved[..., 0].max()) > 60.0 + 1.0  # beyond the paper's box


@pytest.mark.parametrize("compact", [False, True])
def test_the_mixed_adversary_gives_each_aircraft_one_entrys_xi(teacher, tmp_path, compact):
    """attack=mixed over the teacher's and the learner's first-order attacks: every active aircraft's
    Xi is exactly one of the two (the learner's as it was when the env emitted the observation), and
    both occur; also when each entry runs only on the aircraft that drew it."""
    spy = _CaptureBatches()
    cfg = robust_cfg(tmp_path, "mixed", teacher, "curriculum=[1.0]", "max_iterations=3", "attack=mixed",
                     "attack_mix=[first_order@teacher,first_order@policy_critic]", f"attack_mix_compact={compact}")
    train_robust(cfg, hooks=[spy])
    frozen = load_teacher(cfg, make_env(cfg, 1)).critic
    assert len(spy.batches) == 3
    shares = []
    for data, critic, _ in spy.batches:
        data = data[:, 1:]  # the first step is the previous collection's last observation
        adv = data.get(("agents", "observation_adv"))
        match = [(adv == airspace_spoof_transform(c, kappa=cfg.training_kappa()).adversarial_observation(data))
                 .flatten(-2).all(-1) for c in (frozen, critic)]
        active = data.get(("agents", "mask")).reshape(match[0].shape)
        assert bool((match[0] | match[1])[active].all())
        shares.append(float((match[0] & ~match[1])[active].float().mean()))
    assert all(0.35 < share < 0.65 for share in shares), shares  # uniform over two entries


def _kl_to(actor, data, obs):
    """Mean over active aircraft of ``KL(pi(.|S) || pi(.|obs))`` under ``actor`` (eq:inv_kl's KL)."""
    def log_probs(x):
        td = data.clone()
        td.set(("agents", "observation"), x)
        with torch.no_grad():
            return torch.log_softmax(actor.get_dist(td).logits, -1)
    p, q = log_probs(data.get(("agents", "observation_clean"))), log_probs(obs)
    kl = (p.exp() * (p - q)).sum(-1)
    return float(kl[data.get(("agents", "mask")).reshape(kl.shape)].mean())


@pytest.mark.parametrize("target, holds", [("policy_actor", "learner"), ("teacher", "other")])
def test_the_actor_adversary_maximises_the_learners_own_kl(tmp_path, target, holds):
    """attack=policy_kl attack_target=policy_actor: the transform attacks the actor being trained (by
    reference, at every collection), Xi lies in Omega(S), and the KL of eq:inv_kl at Xi under the
    actor that collected it exceeds the KL at the paper's teacher-critic Xi and at a uniform point of
    the box. Warm-started from the shipped teacher: a trained actor, sensitive to the box. With
    attack_target=teacher the attack holds the frozen teacher's actor instead (near the learner's
    after three iterations from its weights, so the KL inequalities hold there too)."""
    spy = _CaptureBatches("policy")
    small = [a for a in TINY if not a.startswith("model.")]  # the shipped teacher's architecture
    cfg = parse_config(RobustConfig, [f"run_dir={tmp_path / 'actor'}", *small, "teacher=nominal_tuned", "warm_start=true",
                                      "curriculum=[1.0]", "max_iterations=3", "attack=policy_kl",
                                      f"attack_target={target}"])
    train_robust(cfg, hooks=[spy])
    teacher_critic = load_teacher(cfg, make_env(cfg, 1)).critic
    kappa = cfg.training_kappa()
    paper = airspace_spoof_transform(teacher_critic, kappa=kappa)
    generator = torch.Generator().manual_seed(0)
    assert len(spy.batches) == 3
    for data, actor, held in spy.batches:
        assert held == holds
        data = data[:, 1:]  # the first step is the previous collection's last observation
        clean, adv = data.get(("agents", "observation_clean")), data.get(("agents", "observation_adv"))
        assert bool(((adv - clean).abs() <= kappa + 1e-4).all())  # Omega(S), eq:uncertainty_set
        uniform = clean + kappa * (2 * torch.rand(clean.shape, generator=generator) - 1)
        own = _kl_to(actor, data, adv)
        assert own > 1.2 * _kl_to(actor, data, paper.adversarial_observation(data))
        assert own > 2.0 * _kl_to(actor, data, torch.where(adv != clean, uniform, clean))


@pytest.mark.parametrize("extra, match", [
    (["attack_target=actor"], r"^attack_target: must be teacher or policy_critic or policy_actor"),
    (["attack=noise"], r"^attack: must be one of"),
    (["attack_target=policy_critic", "attack=uniform"], r"^attack: must be first_order or pgd with attack_target=policy_critic"),
    (["attack_target=policy_actor"], r"^attack: must be policy_kl with attack_target=policy_actor"),
    (["attack_target=policy_critic", "collector.backend=ray"], r"^collector\.backend: must be local"),
    (["attack_target=policy_actor", "attack=policy_kl", "collector.backend=ray"], r"^collector\.backend: must be local"),
    (["attack=mixed"], r"^attack_mix: an empty suite"),
    (["attack=mixed", "attack_mix=[first_order@actor]"], r"^attack_mix: 'first_order@actor': attack first_order needs a target"),
    (["attack=mixed", "attack_mix=[uniform,drag_off]"], r"^attack_mix: must be stateless attacks"),
    (["attack=mixed", "attack_mix=[uniform]", "attack_target=policy_critic"], r"^attack_target: must be teacher with attack=mixed"),
    (["attack_mix=[uniform]"], r"^attack_mix: must be empty unless attack=mixed"),
    (["attack_mix_compact=true"], r"^attack_mix_compact: must be false unless attack=mixed"),
    (["kappa_scale=0"], r"^kappa_scale: must be > 0"),
    (["kappa_scale=nan"], r"^kappa_scale: must be finite"),
    (["attack=mixed", "attack_mix=[uniform,pgd@policy_critic]", "collector.backend=ray"],
     r"^collector\.backend: must be local with the attack_mix entry pgd@policy_critic"),
])
def test_a_bad_adversary_is_a_config_error(teacher, tmp_path, extra, match):
    with pytest.raises(ConfigError, match=match):
        robust_cfg(tmp_path, "never", teacher, *extra)
    assert not (tmp_path / "never").exists()


# ------------------------------------------------------------------------------------ resume
ADVERSARIES = {"teacher": ["attack_target=teacher"], "policy_critic": ["attack_target=policy_critic"],
               "policy_actor": ["attack_target=policy_actor", "attack=policy_kl"],
               "mixed": ["attack=mixed", "attack_mix=[first_order@teacher,pgd@policy_critic,policy_kl@policy_actor]"],
               "mixed_compact": ["attack=mixed", "attack_mix=[first_order@teacher,pgd@policy_critic,policy_kl@policy_actor]",
                                 "attack_mix_compact=true"]}


@pytest.mark.parametrize("target", sorted(ADVERSARIES))
def test_resume_of_a_robust_run_is_bit_identical(teacher, tmp_path, target):
    # budget 1000: R = 0.3 while < 500 transitions were spent (iterations 1-2, ~520), then 0.6, so the
    # curriculum (and the transform's corruption draws) change across the resume point; with
    # a learner target the adversary reads the trained critic or actor, restored from the checkpoint
    args = ["curriculum=[0.3,0.6]", "total_agent_transitions=1000", "checkpoint_every=2", *ADVERSARIES[target]]
    full = run(robust_cfg(tmp_path, "full", teacher, *args, "max_iterations=4"))
    assert full["iteration"] == 4
    part = run(robust_cfg(tmp_path, "part", teacher, *args, "max_iterations=2"))
    assert_state_equal(model_state(tmp_path / "full/checkpoints/iter_000002.pt")["model"],
                       model_state(part["checkpoint"])["model"])
    resumed = run(robust_cfg(tmp_path, "part", teacher, *args, "max_iterations=4", f"resume={part['checkpoint']}"))
    assert resumed["run_dir"] == str(tmp_path / "part")  # in place: the latest checkpoint of its folder
    assert resumed["iteration"] == 4 and resumed["agent_transitions"] == full["agent_transitions"]
    a, b = model_state(full["checkpoint"]), model_state(resumed["checkpoint"])
    for key in ("model", "optimizer", "value_norm", "rng", "counters", "hooks"):
        if key == "counters":
            for timer in ("wall_time", "cpu_time"):  # timings differ between runs
                a[key].pop(timer), b[key].pop(timer)
        assert_state_equal(a[key], b[key])
    full_r = scalars(tmp_path / "full", "train/corruption_prob")
    assert scalars(tmp_path / "part", "train/corruption_prob") == full_r
    assert [r for _, r in full_r] == f32([0.3, 0.3, 0.6, 0.6])  # the resume crossed a curriculum stage
    assert scalars(tmp_path / "part", "loss/kl_inv") == scalars(tmp_path / "full", "loss/kl_inv")

    # a "killed" run (final checkpoint missing) resumed from the full run's periodic checkpoint
    shutil.copytree(tmp_path / "full", tmp_path / "killed")
    (tmp_path / "killed/checkpoints/final.pt").unlink()
    shutil.copy(tmp_path / "killed/checkpoints/iter_000002.pt", tmp_path / "killed/checkpoints/latest.pt")
    killed = run(robust_cfg(tmp_path, "killed", teacher, *args, "max_iterations=4",
                            f"resume={tmp_path / 'killed'}"))
    c = model_state(killed["checkpoint"])
    assert_state_equal(c["model"], a["model"])
    assert_state_equal(c["optimizer"], a["optimizer"])
    rows = scalars(tmp_path / "killed", "train/iteration")
    assert [r for _, r in rows] == [1, 2, 3, 4]  # no duplicated rows after the resume
    assert scalars(tmp_path / "killed", "train/corruption_prob") == full_r


# ------------------------------------------------------------------------------------ robust loss
@pytest.mark.parametrize("r", [0.0, 1.0])
def test_robust_loss_sees_the_curriculum_corruption(teacher, tmp_path, monkeypatch, r):
    batches = []
    original = RobustClipPPOLoss.forward

    def spy(self, tensordict):
        keys = self.tensor_keys
        batches.append({name: tensordict.get(getattr(keys, name)).detach().clone()
                        for name in ("observation", "observation_clean", "observation_adv", "corrupted")})
        return original(self, tensordict)

    monkeypatch.setattr(RobustClipPPOLoss, "forward", spy)
    out = run(robust_cfg(tmp_path, f"r{r}", teacher, f"curriculum=[{r}]", "max_iterations=2"))
    assert batches, "the robust loss was never called"
    obs = torch.cat([b["observation"].flatten(1) for b in batches])
    clean = torch.cat([b["observation_clean"].flatten(1) for b in batches])
    adv = torch.cat([b["observation_adv"].flatten(1) for b in batches])
    corrupted = torch.cat([b["corrupted"].reshape(-1) for b in batches])
    assert not torch.equal(adv, clean)  # Xi is computed for every row, corrupted or not
    if r == 1.0:
        assert corrupted.all()  # every active aircraft's observation is the adversarial one
        assert torch.equal(obs, adv)
        assert (obs != clean).any(dim=1).float().mean() > 0.5
    else:
        assert not corrupted.any() and torch.equal(obs, clean)
    assert [v for _, v in scalars(out["run_dir"], "train/corruption_prob")] == [r, r]
    kl_inv = [v for _, v in scalars(out["run_dir"], "loss/kl_inv")]
    loss_inv = [v for _, v in scalars(out["run_dir"], "loss/loss_inv")]
    assert len(kl_inv) == len(loss_inv) == 2 and all(math.isfinite(v) for v in kl_inv + loss_inv)
    assert loss_inv == pytest.approx([0.01 * v for v in kl_inv], rel=1e-4, abs=1e-12)  # lambda_inv = 0.01
    assert "loss/kl_anchor" in out["last_metrics"] and math.isfinite(out["last_metrics"]["loss/kl_anchor"])


def test_paired_actor_pass_equals_separate_passes_on_the_shared_encoder(teacher, tmp_path, monkeypatch):
    """The loss runs the actor once over each row's observed and other observation (the critic reads the
    embedding of the observed half): loss entries and gradients equal those of separate passes on
    S and Xi (the path taken without the corrupted flag), on the real shared actor-critic."""
    captured = []
    original = RobustClipPPOLoss.forward

    def spy(self, tensordict):
        if not captured:
            captured.append((self, tensordict.clone()))
        return original(self, tensordict)

    monkeypatch.setattr(RobustClipPPOLoss, "forward", spy)
    run(robust_cfg(tmp_path, "paired", teacher, "curriculum=[0.5]", "max_iterations=1"))
    loss, td = captured[0]
    assert loss._categorical_actor  # the paired pass is the one taken with the flag
    flag = td.get(loss.tensor_keys.corrupted)
    assert flag.any() and not flag.all()  # both kinds of rows
    results = []
    for data in (td.clone(), td.exclude(loss.tensor_keys.corrupted)):
        loss.zero_grad()
        out = loss(data)
        sum(v for k, v in out.items() if k.startswith("loss_")).backward()
        results.append(({k: v.detach() for k, v in out.items() if k.startswith(("loss_", "kl_"))},
                        [p.grad.clone() for p in loss.parameters() if p.grad is not None]))
    (out_a, g_a), (out_b, g_b) = results
    assert out_a.keys() == out_b.keys() and {"loss_objective", "loss_critic", "loss_inv", "loss_anchor"} <= out_a.keys()
    for key in out_a:
        torch.testing.assert_close(out_a[key], out_b[key], rtol=1e-5, atol=1e-7, msg=key)
    assert len(g_a) == len(g_b) > 0
    for a, b in zip(g_a, g_b):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-6)
