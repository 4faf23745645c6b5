"""Bad inputs at the CLI: each gets one line naming the key or file, exit status 2, no new folder and
no changed file (issue 11's table; one row per input)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from torchrl_suas.cli import main
from torchrl_suas.pretrained import shipped_path
from torchrl_suas.runs.config import parse_config
from torchrl_suas.training import RobustConfig

TINY = ["num_envs=2", "rollout_steps=20", "env.horizon=40", "env.n_slots=8", "env.min_headway=2",
        "env.arrival_rate=0.3", "epochs=1", "minibatch_size=64", "model.hidden=16", "model.heads=2",
        "progress=false", "threads=1"]

EVAL = ["policies=[no_control]", "corruption_probs=[0]", "episodes=1", "env.horizon=20", "plot=false", "progress=false",
        "bootstrap_reps=100"]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A tiny phase-1 run (checkpoints at iterations 2 and 4) and a tiny robust run from it, plus bad files."""
    root = tmp_path_factory.mktemp("runs")
    cwd = os.getcwd()
    os.chdir(root)
    try:
        assert main(["train", f"run_dir={root / 'base'}", *TINY, "max_iterations=4", "checkpoint_every=2"]) == 0
        assert main(["robust", f"run_dir={root / 'rob'}", f"teacher={root / 'base'}", *TINY, "max_iterations=1"]) == 0
        assert main(["evaluate", f"run_dir={root / 'ev'}", *EVAL]) == 0
    finally:
        os.chdir(cwd)
    (root / "empty.pt").write_bytes(b"")
    (root / "random.pt").write_bytes(torch.Generator().manual_seed(0).initial_seed().to_bytes(8, "little") * 64)
    (root / "text.pt").write_text("not a checkpoint\n")
    (root / "a_file").write_text("x\n")
    for name, partial in (("ev_cut", ""), ("ev_bad", "not a row\n")):  # sweeps stopped before their first rollout
        (root / name).mkdir()
        (root / name / "config.yaml").write_text((root / "ev" / "config.yaml").read_text())
        (root / name / "episodes.partial.jsonl").write_text(partial)
    return root


def _snapshot(root: Path) -> dict:
    return {p: p.read_bytes() for p in root.rglob("*") if p.is_file() and p.name != ".owner"}


# (recipe, arguments with {root} for the fixture folder, fragment the one line must contain)
CASES = [
    ("evaluate", ["attack=banana"], "attack: 'banana'"),
    ("evaluate", ["attack=banana", "corruption_probs=[0]"], "attack: 'banana'"),
    ("train", ["device=banana"], "device:"),
    ("train", ["seed=-1"], "seed:"),
    ("evaluate", ["corruption_probs=[abc]"], "corruption_probs:"),
    ("evaluate", ["corruption_probs=[0.5,0.5]"], "corruption_probs:"),
    ("evaluate", ["policies=[nominal,robust]", "labels=[a,a]"], "policies:"),
    ("train", ["env.speed_min=abc"], "env.speed_min"),
    ("train", ["env.alpha=nan"], "env.alpha"),
    ("train", ["lr=inf"], "lr: must be finite"),
    ("train", ["collector.num_cpus=inf"], "collector.num_cpus: must be finite"),
    ("train", ["env.dt=1000"], "env.dt"),
    ("train", ["env.dt=5"], "env.dt"),  # 5 s x 36 m/s > the 100 m NMAC radius
    ("train", ["learning_rate=1e-3"], "learning_rate"),
    ("train", ["run_dir={root}/a_file"], "a_file is a file"),
    ("train", ["run_dir={root}/base", *TINY], "already holds a run"),
    ("train", [*TINY, "fork=true"], "fork:"),
    ("train", [*TINY, "resume={root}/base/checkpoints/iter_000002.pt"], "fork=true"),
    ("train", [*TINY, "resume={root}/rob/checkpoints/final.pt"], "written by recipe 'robust'"),
    ("train", [*TINY, f"resume={shipped_path('nominal')}"], "not a resumable training checkpoint"),
    ("evaluate", ["policy={root}/empty.pt", "corruption_probs=[0]"], "empty.pt"),
    ("evaluate", ["policy={root}/random.pt", "corruption_probs=[0]"], "random.pt"),
    ("evaluate", ["policy={root}/text.pt", "corruption_probs=[0]"], "text.pt"),
    ("evaluate", ["policy={root}/base/checkpoints/final.pt", "env.max_intruders=3", "corruption_probs=[0]"],
     "n_intruders"),
    ("evaluate", ["policy=robust", "teacher={root}/text.pt"], "teacher:"),
    ("evaluate", [*EVAL, "resume={root}/nowhere"], "resume: {root}/nowhere is not the folder of an evaluate run"),
    ("evaluate", [*EVAL, "resume={root}/ev"], "resume: {root}/ev holds a finished sweep"),
    ("evaluate", [*EVAL, "episodes=2", "resume={root}/ev_cut"], "config.yaml: episodes: recorded 1, this run has 2"),
    ("evaluate", [*EVAL, "resume={root}/ev_bad"], "episodes.partial.jsonl line 1 is not an episode row"),
    ("evaluate", [*EVAL, "run_dir={root}/ev_cut"], "already holds a run (config.yaml, episodes.partial.jsonl...); "
     "continue it with resume={root}/ev_cut"),
    ("evaluate", [*EVAL, "resume={root}/ev_cut", "run_dir={root}/other"], "run_dir: a resumed sweep continues in"),
    ("robust", ["teacher={root}/base", "warm_start=true", *TINY, "model.hidden=32"], "warm_start: "),
    ("robust", ["teacher={root}/text.pt", *TINY], "teacher:"),
    ("robust", ["teacher=no_such_policy", *TINY], "teacher:"),
    ("reproduce", ["preset=tuned", "robust_train.env.lambda_delay=-1"], "robust_train.env.lambda_delay: must be >= 0"),
    ("reproduce", ["robust_train.env.bogus=1"], "robust_train.env.bogus: unknown scenario field"),
    ("reproduce", ["robust_train.banana=1"], "robust_train.banana: must be a field of the robust recipe"),
    ("reproduce", ["preset=tuned", "pretrained=true", "variants=[inv_only]"],
     "variants: must be a subset of the preset's shipped variants ['neither'] with pretrained=true"),
    ("reproduce", ["selection.enabled=true", "selection.eval_seed=20003"],
     "selection.eval_seed: training seed 0's validation rollouts (seeds 20003-20034) meet a test sweep's (20000-20005)"),
    ("reproduce", ["preset=tuned_warm_d005_sel", "selection.budget=3"], "selection.budget: must be one of ["),
]
if not torch.cuda.is_available():
    CASES.append(("train", ["device=cuda"], "CUDA is not available"))


@pytest.mark.parametrize("recipe, args, fragment", CASES, ids=[f"{c[0]}:{' '.join(c[1][:1] + c[1][-1:])}" for c in CASES])
def test_bad_input_is_one_line_exit_2_and_touches_nothing(runs, tmp_path, monkeypatch, capsys, recipe, args, fragment):
    monkeypatch.chdir(tmp_path)
    before = _snapshot(runs)
    status = main([recipe, *(a.format(root=runs) for a in args)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and fragment.format(root=runs) in err[0], err
    assert list(tmp_path.iterdir()) == []  # no run folder (not even outputs/)
    assert _snapshot(runs) == before


def test_a_folder_in_use_is_refused_naming_the_owner(runs, tmp_path, monkeypatch, capsys):
    folder = tmp_path / "busy"
    holder = subprocess.Popen([sys.executable, "-c", (
        "import sys, time; from torchrl_suas.runs.run_folder import claim_run_dir; "
        f"claim_run_dir({str(folder)!r}, 'train'); print('ready', flush=True); time.sleep(60)")],
        stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "ready"
        monkeypatch.chdir(tmp_path)
        before = _snapshot(folder)
        status = main(["train", f"run_dir={folder}", "overwrite=true", *TINY])
        err = capsys.readouterr().err.strip().splitlines()
        assert status == 2 and len(err) == 1 and f"PID {holder.pid}" in err[0], err
        assert _snapshot(folder) == before and sorted(p.name for p in tmp_path.iterdir()) == ["busy"]
    finally:
        holder.kill()
        holder.wait()


def test_two_default_folders_in_the_same_second_are_distinct(tmp_path, monkeypatch):
    from torchrl_suas.runs.run_folder import claim_run_dir, release_run_dir

    monkeypatch.chdir(tmp_path)
    first, second = claim_run_dir("", "evaluate"), claim_run_dir("", "evaluate")
    assert first != second and first.parent == second.parent == Path("outputs/evaluate")
    release_run_dir(first), release_run_dir(second)


def test_robust_accepts_a_shipped_teacher_name():
    cfg = parse_config(RobustConfig, ["teacher=nominal"])
    assert cfg.teacher_path() == shipped_path("nominal")


def test_a_lock_left_by_a_dead_process_is_taken_over_with_a_warning(tmp_path):
    import json
    import socket

    from torchrl_suas.runs.run_folder import OWNER_NAME, claim_run_dir, release_run_dir

    folder = tmp_path / "run"
    folder.mkdir()
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    (folder / OWNER_NAME).write_text(json.dumps({"pid": int(dead.stdout), "host": socket.gethostname()}))
    with pytest.warns(UserWarning, match=f"taking over the lock of PID {int(dead.stdout)}, which is gone"):
        claim_run_dir(str(folder), "reproduce", continues=True)
    assert json.loads((folder / OWNER_NAME).read_text())["pid"] == os.getpid()
    release_run_dir(folder)


def test_train_says_where_its_run_folder_is(runs, capsys):
    capsys.readouterr()  # what the fixture's runs printed
    assert main(["train", f"run_dir={runs / 'printed'}", *TINY, "max_iterations=1"]) == 0
    assert f"train: run folder {runs / 'printed'}" in capsys.readouterr().out


def test_a_finished_stage_whose_checkpoint_has_another_budget_is_rerun(runs):
    from torchrl_suas.experiments.pipeline import _checkpoint_matches
    from torchrl_suas.training import TrainConfig

    final = runs / "base" / "checkpoints" / "final.pt"
    same = parse_config(TrainConfig, [*TINY, "max_iterations=4", "checkpoint_every=2"])
    assert _checkpoint_matches(final, same) is None
    other = parse_config(TrainConfig, [*TINY, "total_agent_transitions=5000000"])
    assert "total_agent_transitions" in _checkpoint_matches(final, other)
    assert "missing" in _checkpoint_matches(runs / "nowhere.pt", same)
