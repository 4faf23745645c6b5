"""Tests of the phase-1 PPO recipe (torchrl_suas.recipes.train, torchrl_suas.training) and checkpoint loading."""

from __future__ import annotations

import dataclasses
import json
import shutil
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict
from torchrl.envs.utils import ExplorationType, set_exploration_type

from torchrl_suas.envs import AirspaceEnv, Route, RouteNetwork
from torchrl_suas.models import ACTION_KEY
from torchrl_suas.io.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from torchrl_suas.runs.config import ConfigError, parse_config
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.envs.keys import MASK_KEY
from torchrl_suas.recipes.train import run
from torchrl_suas.training import (
    TrainConfig,
    TrainHook,
    collector_policy,
    make_advantage,
    make_collector,
    make_env,
    make_loss,
    make_model,
    make_optimizer,
    make_value_norm,
    ppo_update,
    prepare_batch,
    start_episode,
    train,
)

from tiny import TINY, assert_state_equal, model_state


def tiny_cfg(tmp_path, name, *extra):
    return parse_config(TrainConfig, [f"run_dir={tmp_path / name}", *TINY, *extra])


@pytest.fixture(scope="module")
def smoke_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("smoke")
    cfg = tiny_cfg(tmp, "run", "max_iterations=4")
    return cfg, run(cfg)


def test_smoke_run_writes_checkpoint_config_and_csv(smoke_run):
    cfg, out = smoke_run
    run_dir = cfg.run_dir
    assert out["run_dir"] == run_dir and out["iteration"] == 4
    assert out["env_frames"] == 4 * 2 * 20
    assert 0 < out["agent_transitions"] <= out["env_frames"] * 8
    assert out["episodes_completed"] == 2 * 2 and out["episodes_started"] == 2
    from pathlib import Path

    run_dir = Path(run_dir)
    assert (run_dir / "config.yaml").is_file()
    assert "rollout_steps: 20" in (run_dir / "config.yaml").read_text()
    assert {p.name for p in (run_dir / "checkpoints").iterdir()} == {"iter_000002.pt", "latest.pt", "final.pt"}
    assert out["checkpoint"] == str(run_dir / "checkpoints" / "final.pt")
    scalars = run_dir / "logs" / "train" / "scalars"
    for name in ("train/reward", "train/agent_transitions", "train/env_frames", "train/nmac_per_1k_agent_steps",
                 "loss/loss_objective", "loss/loss_critic", "loss/loss_entropy", "episode/nmac_events"):
        assert (scalars / f"{name}.csv").is_file(), name
    rows = (scalars / "train" / "agent_transitions.csv").read_text().splitlines()
    assert len(rows) == 4 and int(float(rows[-1].split(",")[1])) == out["agent_transitions"]
    assert torch.isfinite(torch.tensor(out["last_metrics"]["loss/loss_total"]))


def test_checkpoint_round_trip_via_load_actor_critic(smoke_run):
    cfg, out = smoke_run
    env = AirspaceEnv(cfg.scenario(), batch_size=[3], seed=1)
    ac = load_actor_critic(out["checkpoint"], env)
    assert_state_equal(ac.operator.state_dict(), model_state(out["checkpoint"])["model"])
    assert ac.config.hidden == 16
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        td = ac.policy(env.reset())
    assert td[ACTION_KEY].shape == (3, 8)


LINEAR_SCHEDULES = ("lr_schedule=linear", "entropy_schedule=linear", "total_agent_transitions=20000")


@pytest.mark.parametrize("schedules", [(), LINEAR_SCHEDULES], ids=["constant", "linear"])
def test_resume_is_bit_identical(tmp_path, schedules):
    full = train(tiny_cfg(tmp_path, "full", "max_iterations=4", "checkpoint_every=2", *schedules))
    part = run(tiny_cfg(tmp_path, "part", "max_iterations=2", *schedules))
    # the periodic checkpoint of the full run and the end of the short run are the same state
    assert_state_equal(model_state(tmp_path / "full/checkpoints/iter_000002.pt")["model"],
                       model_state(part["checkpoint"])["model"])
    resumed = run(tiny_cfg(tmp_path, "part", "max_iterations=4", f"resume={part['checkpoint']}", *schedules))
    assert resumed["iteration"] == 4 and resumed["agent_transitions"] == full["agent_transitions"]
    a, b = model_state(full["checkpoint"]), model_state(resumed["checkpoint"])
    for key in ("model", "optimizer", "rng", "counters"):
        if key == "counters":
            for timer in ("wall_time", "cpu_time"):  # timings differ between runs
                a[key].pop(timer), b[key].pop(timer)
        assert_state_equal(a[key], b[key])
    # a "killed" run resumed from the full run's periodic checkpoint (run folder = its own)
    shutil.copytree(tmp_path / "full", tmp_path / "killed")
    (tmp_path / "killed/checkpoints/final.pt").unlink()
    shutil.copy(tmp_path / "killed/checkpoints/iter_000002.pt", tmp_path / "killed/checkpoints/latest.pt")
    killed = run(tiny_cfg(tmp_path, "killed", "max_iterations=4", "checkpoint_every=2", *schedules,
                          f"resume={tmp_path / 'killed/checkpoints/iter_000002.pt'}"))
    assert_state_equal(model_state(killed["checkpoint"])["model"], a["model"])
    rows = (tmp_path / "killed/logs/train/scalars/train/iteration.csv").read_text().splitlines()
    assert [float(r.split(",")[1]) for r in rows] == [1, 2, 3, 4]  # no duplicated rows after resume


def test_resuming_an_earlier_checkpoint_forks_instead_of_rewriting_history(tmp_path):
    full = train(tiny_cfg(tmp_path, "full", "max_iterations=4", "checkpoint_every=2"))
    before = {p: p.read_bytes() for p in (tmp_path / "full").rglob("*") if p.is_file() and p.name != ".owner"}
    early = tmp_path / "full/checkpoints/iter_000002.pt"
    with pytest.raises(ConfigError, match="iteration 2 .* latest checkpoint is iteration 4.*fork=true"):
        run(tiny_cfg(tmp_path, "full", "max_iterations=4", f"resume={early}"))
    forked = run(parse_config(TrainConfig, [*TINY, "max_iterations=4", "checkpoint_every=2", f"resume={early}",
                                            "fork=true"]))
    fork_dir = tmp_path / "full-fork-it2"
    assert forked["run_dir"] == str(fork_dir)
    record = json.loads((fork_dir / "fork.json").read_text())
    assert record["parent_checkpoint"] == str(early) and record["iteration"] == 2
    rows = (fork_dir / "logs/train/scalars/train/iteration.csv").read_text().splitlines()
    assert [float(r.split(",")[1]) for r in rows] == [1, 2, 3, 4]  # the parent's history up to 2, then its own
    assert_state_equal(model_state(forked["checkpoint"])["model"], model_state(full["checkpoint"])["model"])
    after = {p: p.read_bytes() for p in (tmp_path / "full").rglob("*") if p.is_file() and p.name != ".owner"}
    assert after == before  # the parent run is untouched


def test_a_fresh_run_in_a_folder_holding_a_run_is_refused_or_moved_aside(smoke_run, tmp_path):
    cfg, out = smoke_run
    with pytest.raises(ConfigError, match="run_dir: .* already holds a run"):
        run(parse_config(TrainConfig, [*TINY, f"run_dir={cfg.run_dir}", "max_iterations=1"]))
    target = tmp_path / "again"
    first = run(tiny_cfg(tmp_path, "again", "max_iterations=1"))
    marker = target / "checkpoints" / "final.pt"
    content = marker.read_bytes()
    with pytest.warns(UserWarning, match="moved the previous content"):
        run(tiny_cfg(tmp_path, "again", "max_iterations=2", "overwrite=true"))
    moved = [p for p in tmp_path.iterdir() if p.name.startswith("again.old-")]
    assert len(moved) == 1 and (moved[0] / "checkpoints" / "final.pt").read_bytes() == content
    assert first["iteration"] == 1 and load_checkpoint(marker)["state"]["counters"]["iteration"] == 2


def test_corrupt_or_mismatched_checkpoint_is_checkpoint_error(smoke_run, tmp_path):
    cfg, out = smoke_run
    env = AirspaceEnv(cfg.scenario(), batch_size=[1], seed=0)
    good = out["checkpoint"]
    truncated = tmp_path / "truncated.pt"
    data = open(good, "rb").read()
    truncated.write_bytes(data[: len(data) // 2])
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"not a checkpoint at all")
    for path in (truncated, garbage, tmp_path / "missing.pt"):
        with pytest.raises(CheckpointError, match=path.name):
            load_actor_critic(path, env)
    # other env: fewer intruders than the network was trained for
    other = AirspaceEnv(cfg.scenario().__class__(**{**cfg.env, "max_intruders": 3}), batch_size=[1])
    with pytest.raises(CheckpointError, match="n_intruders"):
        load_actor_critic(good, other)
    # tampered weights
    payload = load_checkpoint(good)
    payload["state"]["model"].pop(next(iter(payload["state"]["model"])))
    save_checkpoint(tmp_path / "tampered.pt", payload["state"], metadata=payload["metadata"])
    with pytest.raises(CheckpointError, match="missing keys"):
        load_actor_critic(tmp_path / "tampered.pt", env)
    # not a recipe checkpoint
    save_checkpoint(tmp_path / "plain.pt", {"x": torch.zeros(1)})
    with pytest.raises(CheckpointError, match="architecture"):
        load_actor_critic(tmp_path / "plain.pt", env)
    # resuming with a config that changes the training is refused before any work
    with pytest.raises(CheckpointError, match="lr"):
        run(tiny_cfg(tmp_path, "bad_resume", "lr=1e-3", f"resume={good}"))
    assert not (tmp_path / "bad_resume").exists()


@pytest.mark.parametrize(
    "override, key",
    [
        ("learning_rate=1e-3", "learning_rate"),  # typo
        ("epochs=0", "epochs"),
        ("lr=-1", "lr"),
        ("lmbda=1.5", "lmbda"),
        ("epochs=eight", "epochs"),
        ("rollout_steps=33", "rollout_steps"),  # must divide env.horizon (1000)
        ("loss_critic_type=huber", "loss_critic_type"),
        ("model.hiden=8", "model.hiden"),
        ("model.heads=3", "model.heads"),  # must divide hidden (64)
        ("env.horizn=10", "env.horizn"),
        ("num_envs=3", "num_envs"),
        ("resume=/nonexistent/ckpt.pt", "resume"),
    ],
)
def test_config_errors_are_config_errors(override, key, tmp_path):
    extra = ["collector_workers=2"] if override == "num_envs=3" else []
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        parse_config(TrainConfig, [f"run_dir={tmp_path / 'never'}", override, *extra])
    assert not (tmp_path / "never").exists()


def test_defaults_are_the_papers():
    cfg = TrainConfig()
    assert (cfg.total_agent_transitions, cfg.gamma, cfg.lmbda, cfg.clip_epsilon) == (2_000_000, 0.99, 0.95, 0.2)
    assert (cfg.critic_coeff, cfg.entropy_coeff, cfg.lr, cfg.epochs) == (0.5, 0.1, 2.5e-4, 8)
    assert cfg.iterations_per_episode * cfg.rollout_steps == cfg.scenario().horizon == 1000  # paper scenario
    loss = make_loss(cfg, make_model(cfg, make_env(cfg, 1)))
    coeffs = [float(loss.clip_epsilon), float(loss.entropy_coeff), float(loss.critic_coeff)]
    assert coeffs == pytest.approx([0.2, 0.1, 0.5]) and loss.loss_critic_type == "l2"
    assert loss.loss_mask_key == MASK_KEY


def _corrupt_padded(data: TensorDict) -> TensorDict:
    """Garbage (NaN, random ints/flags) everywhere a padded slot's data lives, masks kept."""
    data = data.clone()
    gen = torch.Generator().manual_seed(123)

    def corrupt(td, pad):
        for key in list(td.keys()):
            if key == "mask":
                continue
            value = td.get(key)
            p = pad.reshape(*pad.shape, *[1] * (value.ndim - pad.ndim)).expand_as(value)
            if value.dtype.is_floating_point:
                junk = torch.full_like(value, float("nan"))
            elif value.dtype == torch.bool:
                junk = torch.rand(value.shape, generator=gen) < 0.5
            else:
                junk = torch.randint(0, 3, value.shape, generator=gen, dtype=value.dtype)
            td.set(key, torch.where(p, junk, value))

    now_pad = ~data.get(MASK_KEY)
    next_pad = ~data.get(("next",) + MASK_KEY)
    corrupt(data.get("agents"), now_pad)
    nxt = data.get(("next", "agents"))
    corrupt(nxt.select("observation", "intruder_mask"), next_pad)  # next observation of padded slots
    corrupt(nxt.select("reward", "done", "terminated", "truncated"), now_pad)  # transitions of padded slots
    return data


def test_padded_slots_do_not_change_the_update(tmp_path):
    cfg = tiny_cfg(tmp_path, "mask", "epochs=2")
    # two crossing 300 m routes: aircraft arrive within the batch and their slots are reused
    short = RouteNetwork(routes=(Route("A", ((0.0, 0.0), (150.0, 0.0), (300.0, 0.0)), ("A0", "X", "A2")),
                                 Route("B", ((150.0, -150.0), (150.0, 0.0), (150.0, 150.0)), ("B0", "X", "B2"))))
    env = AirspaceEnv(dataclasses.replace(cfg.scenario(), network=short), batch_size=[2], seed=0)
    ac = make_model(cfg, env)
    collector = make_collector(cfg, make_env, collector_policy(ac), env=env)
    start_episode(collector, 0, 0)
    data = next(iter(collector))
    collector.shutdown()
    mask = data.get(MASK_KEY)
    assert mask.any() and (~mask).any()  # both active and padded slots
    arrived = data.get(("next", "agents", "terminated")).squeeze(-1) & mask
    assert arrived.any()  # aircraft terminate per agent on arrival ...
    assert (~mask[:, :-1] & mask[:, 1:]).any()  # ... and new aircraft appear in free slots
    gae = make_advantage(cfg)

    def update(batch):
        model = make_model(cfg, env)
        model.operator.load_state_dict(ac.operator.state_dict())
        loss = make_loss(cfg, model)
        optim = make_optimizer(cfg, loss)
        value_norm = make_value_norm(cfg)
        torch.manual_seed(7)
        for _ in range(2):  # the second pass uses the normaliser's statistics of the first
            rows = prepare_batch(batch.clone(), model.critic, gae, value_norm=value_norm)
            metrics = ppo_update(cfg, rows, loss, optim)
        return rows, model.operator.state_dict(), metrics

    rows_a, state_a, metrics_a = update(data.clone())
    rows_b, state_b, metrics_b = update(_corrupt_padded(data))
    assert rows_a.numel() == int(mask.sum())
    assert torch.isfinite(rows_b.get(("agents", "advantage"))).all()
    assert_state_equal(state_a, state_b)
    assert metrics_a == metrics_b
    adv = rows_a.get(("agents", "advantage"))
    assert abs(float(adv.mean())) < 1e-5 and abs(float(adv.std(correction=0)) - 1) < 1e-4


def test_hooks_are_called_and_can_add_metrics(tmp_path):
    calls = []

    class Hook(TrainHook):
        def on_iteration_start(self, ctx):
            calls.append(("start", ctx.state.iteration))

        def on_batch(self, ctx, data):
            calls.append(("batch", tuple(data.shape)))

        def on_iteration_end(self, ctx, metrics):
            metrics["custom/value"] = 1.0

    out = train(tiny_cfg(tmp_path, "hooks", "max_iterations=2", "logger.backend=none"), hooks=[Hook()])
    assert calls == [("start", 0), ("batch", (2, 20)), ("start", 1), ("batch", (2, 20))]
    assert out["last_metrics"]["custom/value"] == 1.0


def test_sigkill_then_resume_matches_uninterrupted_run(tmp_path):
    """A real SIGKILL of a training process, then ``resume=<run folder>``: bit-identical final weights."""
    import os
    import signal
    import subprocess
    import sys
    import time

    args = [*TINY, "checkpoint_every=2", "logger.backend=none"]
    reference = run(parse_config(TrainConfig, [f"run_dir={tmp_path / 'ref'}", *args, "max_iterations=8"]))
    killed_dir = tmp_path / "killed"
    cmd = [sys.executable, "-m", "torchrl_suas.cli", "train", f"run_dir={killed_dir}", *args, "max_iterations=1000"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 120
        while not (killed_dir / "checkpoints" / "iter_000004.pt").exists():
            assert proc.poll() is None and time.time() < deadline, "training subprocess died or stalled"
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    latest = load_checkpoint(killed_dir / "checkpoints" / "latest.pt")["state"]["counters"]["iteration"]
    # the kill may land between writing iter_000004.pt and latest.pt: latest is then iteration 2; either
    # way at most one checkpoint interval (2 iterations) of the >= 4 completed ones is lost
    assert latest in (2, 4, 6)
    resumed = run(parse_config(TrainConfig, [f"run_dir={killed_dir}", *args, "max_iterations=8",
                                             f"resume={killed_dir}"]))
    assert_state_equal(model_state(resumed["checkpoint"])["model"], model_state(reference["checkpoint"])["model"])
