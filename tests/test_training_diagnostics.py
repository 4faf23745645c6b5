"""Training-dynamics diagnostics and the factors varied in docs/training-dynamics.md."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict

from torchrl_suas.io.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from torchrl_suas.runs.config import ConfigError, parse_config, with_added_defaults
from torchrl_suas.runs.stages import MARKER, completed, spec_hash
from torchrl_suas.recipes.train import run
from torchrl_suas.training import TrainConfig, make_env, make_loss, make_model, make_optimizer, ppo_update
from torchrl_suas.training import policy_statistics, scheduled_value, term_gradient_norms

from tiny import TINY, load_tool


def _batch(logits, action, mask, intruders):
    """A collector-shaped batch [B=1, T=1] of N aircraft."""
    n = len(logits)
    return TensorDict({"agents": TensorDict({
        "logits": torch.tensor([[logits]]), "action": torch.tensor([[action]]), "mask": torch.tensor([[mask]]),
        "intruder_mask": torch.tensor([[[[True, s] for s in intruders]]]),
    }, batch_size=[1, 1, n])}, batch_size=[1, 1])


def test_policy_statistics_by_hand():
    # gaps 1.0, 0.25, 3.0 (inactive: ignored), 0.5; intruders seen by aircraft 0 and 3
    data = _batch([[0.0, 1.0, -1.0], [0.5, 0.25, 0.0], [3.0, 0.0, 0.0], [0.0, 0.0, 0.5]],
                  [1, 0, 2, 1], [True, True, False, True], [True, False, True, True])
    out = policy_statistics(data)
    assert out["policy/logit_gap_median"] == pytest.approx(0.5)  # median of 1.0, 0.25, 0.5
    assert out["policy/logit_gap_median_intruders"] == pytest.approx(0.75)  # median of 1.0, 0.5
    assert out["policy/greedy_share/hold"] == pytest.approx(1 / 3)
    assert out["policy/greedy_share/decelerate"] == pytest.approx(1 / 3)
    assert out["policy/greedy_share/accelerate"] == pytest.approx(1 / 3)
    assert out["policy/sampled_share/hold"] == pytest.approx(2 / 3)
    assert out["policy/sampled_share/accelerate"] == 0.0


def test_policy_statistics_without_intruders_or_active_aircraft():
    data = _batch([[0.0, 1.0, 0.0]], [1], [True], [False])
    assert "policy/logit_gap_median_intruders" not in policy_statistics(data)
    assert policy_statistics(_batch([[0.0, 1.0, 0.0]], [1], [False], [True])) == {}


def test_term_gradient_norms_by_hand():
    w = torch.nn.Parameter(torch.tensor([1.0, -2.0]))
    v = torch.nn.Parameter(torch.tensor(3.0))
    terms = {"loss_a": (w ** 2).sum() + v, "loss_b": 0.5 * v ** 2, "kl_x": (w * 0).sum(), "loss_c": torch.tensor(1.0)}
    out = term_gradient_norms(terms, {"w": [w], "v": [v]})
    assert out == pytest.approx({"grad/loss_a/w": math.sqrt(4 + 16), "grad/loss_a/v": 1.0,
                                 "grad/loss_b/w": 0.0, "grad/loss_b/v": 3.0})
    (terms["loss_a"] + terms["loss_b"]).backward()  # the graph is kept for the update
    assert torch.equal(w.grad, torch.tensor([2.0, -4.0]))


def _model_and_rows(*overrides):
    """A tiny model, its loss and PPO rows (active aircraft) of a 30-step rollout."""
    cfg = parse_config(TrainConfig, [*TINY, *overrides])
    env = make_env(cfg)
    ac = make_model(cfg, env)
    loss = make_loss(cfg, ac)
    with torch.no_grad():
        td = env.rollout(30, ac.policy, break_when_any_done=False)
    rows = td.get("agents").reshape(-1)
    rows = rows[rows.get("mask")]
    assert rows.shape[0] > 10
    batch = TensorDict({"agents": rows}, batch_size=rows.batch_size)
    batch.set(("agents", "advantage"), torch.randn(rows.shape[0], 1, generator=torch.Generator().manual_seed(0)))
    batch.set(("agents", "value_target"), torch.zeros(rows.shape[0], 1))
    return cfg, ac, loss, batch


@pytest.mark.parametrize("shared", [True, False])
def test_gradient_routes_of_the_shared_and_separate_encoder(shared):
    cfg, ac, loss, batch = _model_and_rows(f"model.shared_encoder={str(shared).lower()}")
    out = term_gradient_norms(loss(batch), ac.parameter_groups())
    assert out["grad/loss_objective/value_head"] == 0.0 and out["grad/loss_critic/policy_head"] == 0.0
    assert out["grad/loss_objective/encoder"] > 0 and out["grad/loss_critic/value_head"] > 0
    # the paper's shared encoder carries the value loss's gradient; a separate critic encoder does not
    assert (out["grad/loss_critic/encoder"] > 0) is shared
    n_encoder = sum(p.numel() for p in ac.encoder.parameters())
    n_value = sum(p.numel() for p in ac.value_head.parameters())
    assert (n_value > n_encoder) is (not shared)


def test_schedules():
    assert scheduled_value("constant", 0.1, 10**9, 100) == 0.1
    assert scheduled_value("linear", 0.2, 0, 100) == 0.2
    assert scheduled_value("linear", 0.2, 50, 100) == pytest.approx(0.1)
    assert scheduled_value("linear", 2.5e-4, 75, 100) == pytest.approx(6.25e-5)
    assert scheduled_value("linear", 0.2, 150, 100) == 0.0
    with pytest.raises(ValueError, match="schedule"):
        scheduled_value("cosine", 0.1, 0, 1)


def _csv(run_dir, key):
    path = Path(run_dir) / "logs" / "train" / "scalars" / f"{key}.csv"
    return [tuple(float(x) for x in line.split(",")) for line in path.read_text().splitlines()]


@pytest.fixture(scope="module")
def linear_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("linear")
    cfg = parse_config(TrainConfig, [f"run_dir={tmp / 'run'}", *TINY, "max_iterations=3", "entropy_coeff=0.3",
                                     "entropy_schedule=linear", "lr=1e-3", "lr_schedule=linear",
                                     "total_agent_transitions=100000"])
    return cfg, run(cfg)


def test_linear_schedule_is_logged_with_the_diagnostics(linear_run):
    cfg, out = linear_run
    coeff = _csv(cfg.run_dir, "loss/entropy_coeff")
    steps = [s for s, _ in _csv(cfg.run_dir, "train/agent_transitions")]
    # iteration i uses c_H * (1 - transitions before it / budget); logged at the transitions after it
    before = [0.0, *steps[:-1]]
    assert [c for _, c in coeff] == pytest.approx([0.3 * (1 - b / 100000) for b in before])
    assert [lr for _, lr in _csv(cfg.run_dir, "loss/lr")] == pytest.approx([1e-3 * (1 - b / 100000) for b in before])
    # the optimiser stepped with the annealed rate of the last iteration
    groups = load_checkpoint(out["checkpoint"])["state"]["optimizer"]["param_groups"]
    assert [g["lr"] for g in groups] == pytest.approx([1e-3 * (1 - before[-1] / 100000)] * len(groups))
    for key in ("policy/logit_gap_median", "policy/greedy_share/hold", "policy/sampled_share/hold",
                "grad/loss_objective/encoder", "grad/loss_entropy/policy_head", "grad/loss_critic/value_head",
                "loss/clip_fraction", "loss/entropy"):
        values = _csv(cfg.run_dir, key)
        assert len(values) == 3 and all(math.isfinite(v) for _, v in values), key


def test_a_checkpoint_written_before_a_field_existed_resumes(linear_run, tmp_path):
    cfg, out = linear_run
    payload = load_checkpoint(out["checkpoint"])
    payload["state"]["config"].pop("normalize_advantage")  # as written by the code before the field
    old = save_checkpoint(tmp_path / "old.pt", payload["state"], metadata=payload["metadata"])
    again = parse_config(TrainConfig, [*TINY, "entropy_coeff=0.3", "entropy_schedule=linear", "lr=1e-3",
                                       "lr_schedule=linear", "total_agent_transitions=100000", "max_iterations=4",
                                       f"resume={old}", f"run_dir={tmp_path / 'resumed'}"])
    assert run(again)["iteration"] == 4
    off = parse_config(TrainConfig, [*TINY, "entropy_coeff=0.3", "entropy_schedule=linear", "lr=1e-3",
                                     "lr_schedule=linear", "max_iterations=4",
                                     "total_agent_transitions=100000", "normalize_advantage=false",
                                     f"resume={old}", f"run_dir={tmp_path / 'off'}"])
    with pytest.raises(CheckpointError, match="normalize_advantage"):
        run(off)  # the older code normalised: not the same run


def test_stage_records_written_before_a_field_existed(tmp_path):
    spec = {"recipe": "train", **{k: v for k, v in with_added_defaults({}, TrainConfig).items()
                                  if k not in ("run_dir", "resume")}}
    old = {k: v for k, v in spec.items() if k != "entropy_schedule"}
    (tmp_path / MARKER).write_text(json.dumps({"hash": spec_hash(old), "spec": old, "wall_s": 1.0}))
    assert completed(tmp_path, old) is not None
    assert completed(tmp_path, spec) is None  # without the schema: a different spec
    assert completed(tmp_path, spec, TrainConfig) is not None
    assert completed(tmp_path, {**spec, "entropy_schedule": "linear"}, TrainConfig) is None


@pytest.mark.parametrize("override, key", [("entropy_schedule=cosine", "entropy_schedule"),
                                           ("lr_schedule=step", "lr_schedule"),
                                           ("normalize_advantage=maybe", "normalize_advantage"),
                                           ("model.shared_encoder=2", "shared_encoder")])
def test_bad_factor_values_name_the_key(override, key):
    with pytest.raises(ConfigError, match=key):
        parse_config(TrainConfig, [*TINY, override])


def test_a_non_finite_loss_stops_training_before_the_step():
    cfg, ac, loss, batch = _model_and_rows()
    batch.set(("agents", "value_target"), torch.full_like(batch.get(("agents", "value_target")), float("nan")))
    optimizer = make_optimizer(cfg, loss)
    before = {k: v.clone() for k, v in ac.operator.state_dict().items()}
    with pytest.raises(FloatingPointError, match="loss_critic"):
        ppo_update(cfg, batch, loss, optimizer)
    assert all(torch.equal(before[k], v) for k, v in ac.operator.state_dict().items())


def test_the_dynamics_tool_evaluates_every_checkpoint_and_sweeps_changed_checkpoints_again(tmp_path, capsys):
    """``tools/training_dynamics.py``: one row per checkpoint, mode and R, joined to the logged scalars;
    its evaluation is reused while the run's checkpoints are the same and redone when they change."""
    run_dir = tmp_path / "run"
    run(parse_config(TrainConfig, [f"run_dir={run_dir}", *TINY, "max_iterations=4", "checkpoint_every=2"]))
    tool = load_tool("training_dynamics")
    args = ["--runs", f"tiny={run_dir}", "--out", str(tmp_path / "dyn"), "--episodes", "2", "--teacher",
            str(run_dir), "--corruption-probs", "0", "0.9", "--set", "env.horizon=40", "env.n_slots=8",
            "env.min_headway=2", "env.arrival_rate=0.3", "max_batch=4", "device=cpu"]

    def rows():
        with (tmp_path / "dyn" / "dynamics.csv").open() as f:
            return list(csv.DictReader(f))

    assert tool.main(args) == 0
    table = rows()
    assert sorted((int(r["iteration"]), float(r["R"]), r["action_mode"]) for r in table) == [
        (i, r, m) for i in (2, 4) for r in (0.0, 0.9) for m in ("greedy", "sampled")]
    assert all(r["episodes"] == "2" and math.isfinite(float(r["entropy"])) for r in table)
    assert (tmp_path / "dyn" / "dynamics.png").stat().st_size > 0
    capsys.readouterr()
    assert tool.main(args) == 0
    assert "up to date" in capsys.readouterr().err
    (run_dir / "checkpoints" / "iter_000002.pt").unlink()
    assert tool.main(args) == 0
    assert "the recorded config differs" in capsys.readouterr().err
    assert sorted({int(r["iteration"]) for r in rows()}) == [4]
    assert tool.main(["--runs", f"bad={tmp_path / 'missing'}", *args[2:]]) == 2
