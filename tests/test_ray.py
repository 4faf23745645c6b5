"""``backend=ray`` (issue 16): reproduce / evaluate work as Ray tasks, TorchRL's Ray collector for training.

One local Ray instance serves the module: 2 CPUs, no dashboard, a temporary ``_temp_dir`` removed
afterwards (Ray needs the ``[distributed]`` extra, which the README's test command installs).
"""

from __future__ import annotations

import csv
import functools
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import pytest
import ray

from tiny import TINY, assert_state_equal, model_state
from torchrl_suas.cli import main
from torchrl_suas.envs.keys import CORRUPTED_KEY, MASK_KEY
from torchrl_suas.runs.config import RayConfig, parse_config
from torchrl_suas.training.config import RobustConfig, TrainConfig
from torchrl_suas.training.phases import train_nominal


@pytest.fixture(scope="module")
def ray_instance():
    temp = tempfile.mkdtemp(prefix="ray-")  # short: Ray's socket paths must stay under 108 characters
    ray.init(num_cpus=2, include_dashboard=False, _temp_dir=temp, log_to_driver=False)
    try:
        yield
    finally:
        ray.shutdown()
        shutil.rmtree(temp, ignore_errors=True)


def test_reproduce_quick_on_ray_gives_the_local_results(ray_instance, tmp_path):
    from torchrl_suas.recipes.reproduce import ReproduceConfig, run

    args = ["preset=quick", "progress=false", "threads=1", "variants=[neither]", "episodes=1",
            "corruption_probs=[0.0,1.0]", "selection.enabled=true", "selection.episodes=1",
            "selection.corruption_probs=[0.95]", "robust_train.checkpoint_every=1"]
    local = run(parse_config(ReproduceConfig, [*args, f"run_dir={tmp_path / 'local'}"]))
    on_ray = run(parse_config(ReproduceConfig, [*args, f"run_dir={tmp_path / 'ray'}", "backend=ray"]))
    assert [s["stage"] for s in on_ray["stages"]] == [s["stage"] for s in local["stages"]] == [
        "seed0/nominal", "seed0/robust", "seed0/neither", "seed0/select_robust", "seed0/select_neither", "seed0/eval"]
    for name in ("results.csv", "seed0/eval/episodes.csv", "seed0/select_robust/selection.csv",
                 "seed0/select_neither/validation/episodes.csv"):  # the same per-episode numbers, the same choice
        ray_text, local_text = ((tmp_path / side / name).read_text().replace(str(tmp_path / side), "<run>")
                                for side in ("ray", "local"))
        assert ray_text == local_text, name
    rows = list(csv.DictReader(open(tmp_path / "ray" / "results.csv")))
    assert {r["policy"] for r in rows} == {"nominal", "robust", "neither"} and len(rows) == 6
    for policy in ("nominal", "robust", "neither"):  # the same checkpoint for every training stage
        ckpt = f"seed0/{policy}/checkpoints/final.pt"
        assert_state_equal(model_state(tmp_path / "ray" / ckpt)["model"], model_state(tmp_path / "local" / ckpt)["model"])
    # the stage records are the same as the local backend's: backend=ray continues a local run (all skipped)
    again = run(parse_config(ReproduceConfig, [*args, f"run_dir={tmp_path / 'local'}", "backend=ray"]))
    assert [s["finished"] for s in again["stages"]] == [s["finished"] for s in local["stages"]]


def test_a_killed_training_task_is_retried_and_resumes_from_its_checkpoint(ray_instance, tmp_path):
    from torchrl_suas.experiments.ray_stages import TrainingTask, submit_training

    args = [*TINY, "checkpoint_every=2", "logger.backend=none", "max_iterations=24"]
    folder = tmp_path / "stage"
    task = TrainingTask(0, "nominal", "train", folder, [*args, f"run_dir={folder}"])
    ref = submit_training(task, RayConfig(max_retries=2), threads=1)
    deadline = time.time() + 120
    while not (folder / "checkpoints" / "iter_000004.pt").exists():
        assert time.time() < deadline, "the training task did not reach its second checkpoint"
        time.sleep(0.02)
    worker = int(json.loads((folder / ".owner").read_text())["pid"])  # the Ray worker running it
    os.kill(worker, signal.SIGKILL)
    out = ray.get(ref, timeout=240)
    assert out["pid"] != worker  # Ray reran the task in another worker process ...
    assert out["result"]["resumed_from_iteration"] in (2, 4, 6)  # ... which resumed from the latest checkpoint
    assert out["result"]["iterations"] == 24
    reference = train_nominal(parse_config(TrainConfig, [*args, f"run_dir={tmp_path / 'uninterrupted'}"]))
    assert_state_equal(model_state(out["result"]["checkpoint"])["model"], model_state(reference["checkpoint"])["model"])


def test_train_and_robust_with_two_ray_collectors(ray_instance, tmp_path):
    from torchrl_suas.training.builders import load_teacher, make_env, make_robust_env, make_robust_loss
    from torchrl_suas.training.curriculum import CurriculumHook
    from torchrl_suas.training.loop import TrainHook, train

    args = [*TINY, "max_iterations=2", "logger.backend=none"]
    ray_args = ["collector.backend=ray", "collector.num_collectors=2"]
    out = train_nominal(parse_config(TrainConfig, [*args, *ray_args, f"run_dir={tmp_path / 'ray'}"]))
    losses = {k: v for k, v in out["last_metrics"].items() if k.startswith("loss/loss_")}
    assert {"loss/loss_objective", "loss/loss_critic", "loss/loss_entropy"} <= set(losses)
    assert all(math.isfinite(v) for v in losses.values()), losses
    # two Ray collectors collect what two MultiSyncCollector processes collect: the same weights
    local = train_nominal(parse_config(TrainConfig, [*args, "collector_workers=2", f"run_dir={tmp_path / 'mp'}"]))
    assert_state_equal(model_state(out["checkpoint"])["model"], model_state(local["checkpoint"])["model"])

    class Corrupted(TrainHook):  # the fraction of active aircraft the actors' transforms corrupted
        fractions: list = []

        def on_batch(self, ctx, data):
            mask = data.get(MASK_KEY)
            self.fractions.append(float(data.get(CORRUPTED_KEY).squeeze(-1)[mask].float().mean()))

    cfg = parse_config(RobustConfig, [*args, *ray_args, f"teacher={out['checkpoint']}", "curriculum=[0.5]",
                                      "max_iterations=1", f"run_dir={tmp_path / 'robust'}"])
    teacher = load_teacher(cfg, make_env(cfg, 1))
    robust = train(cfg, recipe="robust", env_factory=make_robust_env, hooks=[CurriculumHook(), Corrupted()],
                   loss_factory=functools.partial(make_robust_loss, teacher_policy=teacher.policy))
    assert robust["last_metrics"]["train/corruption_prob"] == 0.5
    assert 0.3 < Corrupted.fractions[0] < 0.7  # R = 0.5 reached the transforms in the actors
    assert all(math.isfinite(v) for k, v in robust["last_metrics"].items() if k.startswith("loss/loss_"))


def test_a_bad_ray_address_exits_2_with_one_line(tmp_path, capsys):
    run_dir = tmp_path / "run"
    assert main(["evaluate", "backend=ray", "ray.address=not-an-address", f"run_dir={run_dir}"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "ray.address" in err
    # a well-formed address where no cluster answers; a fresh process: this one may be connected to Ray
    proc = subprocess.run([sys.executable, "-m", "torchrl_suas.cli", "reproduce", "backend=ray",
                           "ray.address=127.0.0.1:1", f"run_dir={run_dir}"], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "ray.address" in lines[0] and "127.0.0.1:1" in lines[0], proc.stderr
    assert not run_dir.exists()
