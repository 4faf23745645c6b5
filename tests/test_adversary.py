"""The learned adversary: the targeted attack, the director (``pa_ad``), the victim's MDP
(:class:`VictimTransform`), the ``adversary`` recipe and the suite entry ``pa_ad@adversary``."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tensordict import TensorDict
from torchrl.envs import TransformedEnv

from torchrl_suas.envs import AirspaceEnv, ScenarioConfig
from torchrl_suas.envs.keys import ACTION_KEY, MASK_KEY, OBS_KEY, REWARD_KEY
from torchrl_suas.evaluation.config import EvalConfig
from torchrl_suas.evaluation.suite import parse_suite
from torchrl_suas.models import make_actor_critic
from torchrl_suas.recipes.adversary import AdversaryConfig
from torchrl_suas.recipes.adversary import run as adversary_run
from torchrl_suas.recipes.evaluate import run as evaluate_run
from torchrl_suas.recipes.train import TrainConfig
from torchrl_suas.recipes.train import run as train_run
from torchrl_suas.runs.config import ConfigError, parse_config
from torchrl_suas.transforms import DirectorAttack, TargetedPolicyAttack, VictimTransform
from torchrl_suas.transforms.attacks import AttackContext

from tiny import TINY, assert_state_equal, model_state

W = torch.tensor([[1.0, 0.0], [0.0, 1.0], [-1.0, -1.0]])  # logits = W x of a linear policy on x in R^2


def linear_policy(x):
    return x @ W.T


def ctx_with_target(target, n=1):
    td = TensorDict({"agents": TensorDict({"action": torch.as_tensor(target).reshape(n)}, batch_size=[n])},
                    batch_size=[])
    return AttackContext(generator=torch.Generator().manual_seed(0), event_dims=1, env_dims=0, tensordict=td)


# --------------------------------------------------------------------------- the targeted attack, by hand
@pytest.mark.parametrize("target, expected", [(0, [0.5, 0.0]), (1, [0.0, 2.0]), (2, [-0.5, -2.0])])
def test_targeted_attack_one_step_by_hand(target, expected):
    """At S = 0 the policy is uniform, so grad_x log pi(a|x) = W_a - mean_b W_b = W_a (the rows sum to 0):
    one full step (step_size 1) moves to S + kappa * sign(W_a); sign(0) = 0 leaves an entry at S."""
    kappa = torch.tensor([0.5, 2.0])
    attack = TargetedPolicyAttack(linear_policy, steps=1, step_size=1.0)
    xi = attack(torch.zeros(1, 2), kappa, ctx_with_target(target))
    assert torch.equal(xi, torch.tensor([expected]))


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**16), target=st.integers(0, 2), steps=st.integers(1, 4),
       kappa=st.sampled_from([0.0, 0.1, 1.0, 5.0]))
def test_targeted_attack_never_lowers_the_target_log_prob_and_stays_in_the_box(seed, target, steps, kappa):
    g = torch.Generator().manual_seed(seed)
    obs = torch.randn(4, 2, generator=g) * 3
    k = torch.full((2,), kappa)
    attack = TargetedPolicyAttack(linear_policy, steps=steps)
    xi = attack(obs, k, ctx_with_target([target] * 4, n=4))
    assert ((xi - obs).abs() <= k + 1e-6).all()
    logp = lambda x: torch.log_softmax(linear_policy(x), -1)[:, target]  # noqa: E731
    assert (logp(xi) >= logp(obs) - 1e-6).all()  # the start S is one of the iterates kept


def test_targeted_attack_needs_its_target():
    with pytest.raises(KeyError, match="target action"):
        TargetedPolicyAttack(linear_policy)(torch.zeros(1, 2), torch.ones(2), AttackContext(event_dims=1))


def test_director_draws_its_target_and_realises_it():
    """A director certain of action 2 gives the targeted attack towards 2; draws are seeded."""
    director = lambda x: torch.tensor([-30.0, -30.0, 30.0]).expand(*x.shape[:-1], 3)  # noqa: E731
    obs, kappa = torch.randn(5, 2), torch.tensor([0.5, 2.0])
    xi = DirectorAttack(director, linear_policy, steps=3)(obs, kappa, AttackContext(
        generator=torch.Generator().manual_seed(1), event_dims=1))
    towards_2 = TargetedPolicyAttack(linear_policy, steps=3)(obs, kappa, ctx_with_target([2] * 5, n=5))
    assert torch.equal(xi, towards_2)
    uniform = lambda x: torch.zeros(*x.shape[:-1], 3)  # noqa: E731
    draws = [DirectorAttack(uniform, linear_policy).target(torch.zeros(200, 2), AttackContext(
        generator=torch.Generator().manual_seed(s), event_dims=1)) for s in (7, 7, 8)]
    assert torch.equal(draws[0], draws[1]) and not torch.equal(draws[0], draws[2])
    assert set(draws[0].tolist()) == {0, 1, 2}


# --------------------------------------------------------------------------- the victim's MDP
def victim_env(seed=0, **kwargs):
    base = AirspaceEnv(ScenarioConfig(n_slots=8, min_headway=2, arrival_rate=0.3, horizon=40), batch_size=[2],
                       seed=seed)
    victim = make_actor_critic(base)
    return base, victim, VictimTransform(victim.policy, base.config, seed=seed, **kwargs)


def test_the_airspace_flies_the_victims_action_and_the_data_keep_the_directors():
    base, victim, transform = victim_env(victim_mode="greedy")
    env = TransformedEnv(base, transform)
    td = env.reset()
    for _ in range(15):  # traffic builds up
        td = env.step(td.set(ACTION_KEY, torch.ones_like(td[MASK_KEY], dtype=torch.long)))["next"]
    director = torch.zeros_like(td[MASK_KEY], dtype=torch.long)
    td.set(ACTION_KEY, director)
    sent = transform.inv(td)
    view = transform.victim_view(td)
    assert torch.equal(td[ACTION_KEY], director)  # the collected data keep the director's a*
    assert torch.equal(sent[ACTION_KEY], view[ACTION_KEY])  # the airspace gets the victim's action
    assert view["agents", "corrupted"][td[MASK_KEY]].all()  # R = 1: every active aircraft observes Xi
    kappa = torch.tensor([60.0, 60.0, math.radians(5.0), 2.0, 60.0, 0.0])
    assert ((view[OBS_KEY] - td[OBS_KEY]).abs() <= kappa + 1e-3).all()
    with torch.no_grad():  # greedy: the victim's argmax on what it observes
        logits = victim.policy.get_dist(view.select(*victim.policy.in_keys).copy()).logits
    active = td[MASK_KEY]
    assert torch.equal(view[ACTION_KEY][active], logits.argmax(-1)[active])


def test_the_adversarys_reward_is_minus_the_separation_penalty_by_hand():
    """r = q + g(u): an aircraft that accelerated (g = -lambda_u = -0.001) with r = -0.05 has q = -0.049,
    so the adversary earns 0.049; holding with r = -0.02 earns 0.02; an inactive slot earns 0."""
    base, _, transform = victim_env()
    action = torch.tensor([[2, 1, 0]])
    mask = torch.tensor([[True, True, False]])
    data = TensorDict({"agents": TensorDict({"action": action, "mask": mask}, batch_size=[1, 3])}, batch_size=[1])
    nxt = TensorDict({"agents": TensorDict({"reward": torch.tensor([[[-0.05], [-0.02], [0.0]]])}, batch_size=[1, 3])},
                     batch_size=[1])
    reward = transform._step(data, nxt)[REWARD_KEY].squeeze(-1)
    assert torch.allclose(reward, torch.tensor([[0.049, 0.02, 0.0]]), atol=1e-7)


def test_victim_transform_refuses_a_delay_term_and_bad_modes():
    base = AirspaceEnv(ScenarioConfig(lambda_delay=0.005), batch_size=[1])
    victim = make_actor_critic(base)
    with pytest.raises(ValueError, match="lambda_delay"):
        VictimTransform(victim.policy, base.config)
    with pytest.raises(ValueError, match="victim_mode"):
        VictimTransform(victim.policy, AirspaceEnv(batch_size=[1]).config, victim_mode="argmax")


# --------------------------------------------------------------------------- the recipe and the suite entry
@pytest.fixture(scope="module")
def victim(tmp_path_factory):
    """A tiny phase-1 run: the victim's run folder."""
    tmp = tmp_path_factory.mktemp("victim")
    out = train_run(parse_config(TrainConfig, [f"run_dir={tmp / 'nominal'}", *TINY, "max_iterations=2"]))
    return Path(out["run_dir"])


def adversary_cfg(path, victim, *extra):
    return parse_config(AdversaryConfig, [f"run_dir={path}", *TINY, f"victim={victim}", *extra])


def test_adversary_resume_is_bit_identical(victim, tmp_path):
    full = adversary_run(adversary_cfg(tmp_path / "full", victim, "max_iterations=4", "checkpoint_every=2"))
    part = adversary_run(adversary_cfg(tmp_path / "part", victim, "max_iterations=2"))
    resumed = adversary_run(adversary_cfg(tmp_path / "part", victim, "max_iterations=4",
                                          f"resume={part['checkpoint']}"))
    a, b = model_state(full["checkpoint"]), model_state(resumed["checkpoint"])
    for key in ("model", "optimizer", "rng"):
        assert_state_equal(a[key], b[key])
    assert a["config"]["victim"] == str(victim)


@pytest.mark.parametrize("extra, key", [
    (["victim="], "victim"),
    (["victim_mode=argmax"], "victim_mode"),
    (["corruption_prob=0"], "corruption_prob"),
    (["attack_steps=0"], "attack_steps"),
    (["env.lambda_delay=0.005"], "env.lambda_delay"),
    (["collector_workers=2"], "collector_workers"),
])
def test_adversary_config_errors_name_the_key(victim, tmp_path, extra, key):
    with pytest.raises(ConfigError, match=f"^{key}:"):
        parse_config(AdversaryConfig, [f"run_dir={tmp_path / 'x'}", *TINY, f"victim={victim}", *extra])
    assert not (tmp_path / "x").exists()


@pytest.fixture(scope="module")
def director(victim, tmp_path_factory):
    """A tiny director of the tiny victim: its run folder."""
    run_dir = tmp_path_factory.mktemp("director") / "run"
    return adversary_run(adversary_cfg(run_dir, victim, "max_iterations=2"))["run_dir"]


def sweep_args(victim):
    return [f"policies=[{victim},no_control]", "labels=[nominal,no_control]", "episodes=2",
            "corruption_probs=[0.0,1.0]", "action_modes=[greedy,sampled]", "env.horizon=40", "env.n_slots=8",
            "env.min_headway=2", "env.arrival_rate=0.3", "progress=false", "plot=false", "workers=1", "threads=1"]


def episode_rows(folder):
    rows = (Path(folder) / "episodes.csv").read_text().splitlines()
    return [dict(zip(rows[0].split(","), r.split(","))) for r in rows[1:]]


def test_pa_ad_in_a_sweep_and_its_adversaries_checks(victim, director, tmp_path):
    common = sweep_args(victim)
    cfg = parse_config(EvalConfig, [f"run_dir={tmp_path / 'eval'}", *common, f"adversaries=[{director},'']",
                                    "attacks=[pa_ad@adversary,uniform]"])
    evaluate_run(cfg)
    cells = episode_rows(tmp_path / "eval")
    pa = [c for c in cells if c["attack"] == "pa_ad@adversary" and c["policy"] == "nominal"]
    assert len(pa) == 2 * 2 * 2  # R x episodes x modes
    at_zero = lambda a: [(c["action_mode"], c["episode"], c["nmac_events"], c["min_separation"])  # noqa: E731
                         for c in cells if c["attack"] == a and c["policy"] == "nominal" and float(c["R"]) == 0]
    assert at_zero("pa_ad@adversary") == at_zero("uniform")  # no attack acts at R = 0: the same traffic
    assert parse_suite(["pa_ad@adversary"])[0].learned
    pa_ad = "attacks=[pa_ad@adversary]"
    errors = [
        ([pa_ad], "adversaries: must be a learned adversary"),
        ([pa_ad, f"adversaries=[{director}]"], "adversaries: must be empty or one per policy"),
        ([pa_ad, f"adversaries=[{tmp_path}/nowhere,'']"], "adversaries: must be an existing checkpoint"),
        (["attacks=[uniform]", f"adversaries=[{director},'']"], "adversaries: must be empty without"),
    ]
    for extra, message in errors:
        with pytest.raises(ConfigError, match=message):
            parse_config(EvalConfig, [f"run_dir={tmp_path / 'bad'}", *common, *extra])
    other = Path(train_run(parse_config(TrainConfig, [f"run_dir={tmp_path / 'other'}", *TINY, "max_iterations=1",
                                                      "seed=3"]))["run_dir"])
    with pytest.raises(ConfigError, match="adversaries: must be a director trained against"):
        parse_config(EvalConfig, [f"run_dir={tmp_path / 'bad'}", *common, f"policies=[{other},no_control]",
                                  f"adversaries=[{director},'']", "attacks=[pa_ad@adversary]"])
    assert not (tmp_path / "bad").exists()


def test_merge_sweeps_carries_each_policys_director(victim, director, tmp_path):
    """A pa_ad sweep joined with a uniform sweep of the same traffic is the sweep of both entries."""
    from tiny import load_tool

    runs = {}
    for name, attacks, extra in [("both", "[pa_ad@adversary,uniform]", [f"adversaries=[{director},'']"]),
                                 ("pa", "[pa_ad@adversary]", [f"adversaries=[{director},'']"]),
                                 ("un", "[uniform]", [])]:
        evaluate_run(parse_config(EvalConfig, [f"run_dir={tmp_path / name}", *sweep_args(victim), *extra,
                                               f"attacks={attacks}"]))
        runs[name] = tmp_path / name
    merge = load_tool("merge_sweeps")
    assert merge.main(["--sweep", str(runs["un"]), "--sweep", str(runs["pa"]), "--policies", "nominal", "no_control",
                       "--out", str(tmp_path / "joined")]) == 0
    key = lambda r: tuple(sorted(r.items()))  # noqa: E731
    assert sorted(map(key, episode_rows(tmp_path / "joined"))) == sorted(map(key, episode_rows(runs["both"])))
    config = (tmp_path / "joined/config.yaml").read_text()
    assert f"- {director}" in config and "pa_ad@adversary" in config


def test_strip_checkpoint_keeps_what_evaluation_needs(director, tmp_path, capsys):
    from tiny import load_tool

    strip = load_tool("strip_checkpoint")
    out = strip.strip(director, tmp_path / "director.pt")
    kept, full = model_state(out), model_state(Path(director) / "checkpoints" / "latest.pt")
    assert set(kept) == {"model", "config", "counters"}
    assert_state_equal(kept["model"], full["model"])
    assert kept["config"]["victim"] == full["config"]["victim"]
    for source, target, message in ((tmp_path / "nowhere", tmp_path / "x.pt", "not a checkpoint"),
                                    (director, out, "exists")):
        with pytest.raises(SystemExit) as error:
            strip.strip(source, target)
        assert error.value.code == 2 and message in capsys.readouterr().err
