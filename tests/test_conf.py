"""The Hydra YAML configs (torchrl_suas/conf) and the CLI options that use them: --config-dir,
--config-name, --cfg job, -m (multirun)."""

from __future__ import annotations

import shutil

import pytest
import torch
import yaml
from omegaconf import OmegaConf

from torchrl_suas.cli import main
from torchrl_suas.io.checkpoint import load_checkpoint
from torchrl_suas.recipes.registry import RECIPES
from torchrl_suas.runs.compose import CONF_DIR, load_presets, sweep_jobs

from tiny import TINY

PAPER_GRID = [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85,
              0.9, 0.95, 1.0]


@pytest.mark.parametrize("name", sorted(RECIPES))
def test_every_recipe_yaml_is_its_schema_defaults_key_for_key(name):
    shipped = OmegaConf.to_container(OmegaConf.load(CONF_DIR / f"{name}.yaml"))
    defaults = OmegaConf.to_container(OmegaConf.structured(RECIPES[name].schema))
    assert shipped == defaults, f"conf/{name}.yaml differs from the schema: run python tools/write_conf.py"


def test_presets_are_the_documented_values():
    assert load_presets() == {
        "quick": {"seeds": [0], "total_agent_transitions": 3000, "episodes": 2, "corruption_probs": [0.0, 0.5, 1.0],
                  "train": {"num_envs": 4, "rollout_steps": 50}, "train_env": {"horizon": 200},
                  "eval_env": {"horizon": 300}},
        "paper": {"seeds": [0, 1, 2], "total_agent_transitions": 2_000_000, "episodes": 100,
                  "corruption_probs": PAPER_GRID, "train": {}, "train_env": {}, "eval_env": {}},
        "tuned": {"seeds": [0, 1, 2, 3, 4], "total_agent_transitions": 2_000_000, "episodes": 100,
                  "corruption_probs": PAPER_GRID, "train": {"entropy_coeff": 0.01}, "train_env": {}, "eval_env": {},
                  "variants": ["neither"], "shipped": "_tuned"},
        "tuned_x4_d005": {"seeds": [0, 1, 2, 3, 4], "total_agent_transitions": 2_000_000, "episodes": 100,
                          "corruption_probs": PAPER_GRID, "train": {"entropy_coeff": 0.01}, "train_env": {},
                          "eval_env": {}, "variants": ["neither"],
                          "robust_train": {"total_agent_transitions": 8_000_000, "env": {"lambda_delay": 0.005}},
                          "shipped": {"nominal": "_tuned", "robust": "_x4_d005_tuned", "neither": "_x4_d005_tuned"}},
        "tuned_warm_d005_sel": {"seeds": [0, 1, 2, 3, 4], "total_agent_transitions": 2_000_000, "episodes": 100,
                                "corruption_probs": PAPER_GRID, "train": {"entropy_coeff": 0.01}, "train_env": {},
                                "eval_env": {}, "variants": ["neither"],
                                "robust_train": {"warm_start": True, "checkpoint_every": 10,
                                                 "env": {"lambda_delay": 0.005}},
                                "selection": {"enabled": True},
                                "shipped": {"nominal": "_tuned", "robust": "_warm_d005_sel_tuned",
                                            "neither": "_warm_d005_sel_tuned"}},
        "tuned_warm_d005_x2_sel": {"seeds": [0, 1, 2, 3, 4], "total_agent_transitions": 2_000_000, "episodes": 100,
                                   "corruption_probs": PAPER_GRID, "train": {"entropy_coeff": 0.01}, "train_env": {},
                                   "eval_env": {}, "variants": ["neither"],
                                   "robust_train": {"warm_start": True, "checkpoint_every": 10,
                                                    "env": {"lambda_delay": 0.005},
                                                    "total_agent_transitions": 4_000_000},
                                   "selection": {"enabled": True},
                                   "shipped": {"nominal": "_tuned", "robust": "_warm_d005_x2_sel_tuned",
                                               "neither": "_warm_d005_x2_sel_tuned"}},
    }


def test_sweep_jobs_are_the_cartesian_product_last_key_fastest():
    assert sweep_jobs(["seed=0,1", "lr=0.1", "epochs=1,2"]) == [
        ["seed=0", "lr=0.1", "epochs=1"], ["seed=0", "lr=0.1", "epochs=2"],
        ["seed=1", "lr=0.1", "epochs=1"], ["seed=1", "lr=0.1", "epochs=2"]]
    assert sweep_jobs(["seed=range(0,3)"]) == [["seed=0"], ["seed=1"], ["seed=2"]]


def test_cfg_job_prints_the_resolved_config_of_a_user_copy(tmp_path, capsys):
    mine = yaml.safe_load((CONF_DIR / "train.yaml").read_text())
    mine["epochs"], mine["env"] = 3, {"horizon": 200}
    (tmp_path / "mine.yaml").write_text(yaml.safe_dump(mine))
    assert main(["train", "--config-dir", str(tmp_path), "--config-name", "mine", "--cfg", "job", "lr=0.001"]) == 0
    printed = yaml.safe_load(capsys.readouterr().out)
    assert (printed["epochs"], printed["env"], printed["lr"]) == (3, {"horizon": 200}, 0.001)
    assert printed["clip_epsilon"] == 0.2  # the rest is the schema's default
    assert not any(tmp_path.glob("outputs")) and not (tmp_path / "outputs").exists()


@pytest.mark.parametrize("content, key", [("epochs: many\n", "epochs"), ("no_such_key: 1\n", "no_such_key"),
                                          ("env: {horizon: -5}\n", "env.horizon")])
def test_a_bad_user_file_is_one_line_naming_the_key_exit_2(tmp_path, capsys, content, key):
    (tmp_path / "bad.yaml").write_text(content)
    run_dir = tmp_path / "run"
    assert main(["train", "--config-dir", str(tmp_path), "--config-name", "bad", f"run_dir={run_dir}"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err
    assert not run_dir.exists()


@pytest.mark.parametrize("args, key", [(["--cfg", "all"], "--cfg"), (["--config-name", "x"], "--config-name"),
                                       (["--config-dir"], "--config-dir"), (["--nope"], "--nope"),
                                       (["--config-dir", "/nonexistent", "--config-name", "x"], "--config-name")])
def test_bad_options_exit_2(capsys, args, key):
    assert main(["train", *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and key in err


def test_a_run_reruns_from_its_own_config_yaml(tmp_path):
    first = tmp_path / "first"
    assert main(["train", *TINY, "max_iterations=2", "seed=3", f"run_dir={first}"]) == 0
    again = tmp_path / "again"
    assert main(["train", "--config-dir", str(first), "--config-name", "config", f"run_dir={again}"]) == 0
    a = load_checkpoint(first / "checkpoints" / "final.pt")["state"]["model"]
    b = load_checkpoint(again / "checkpoints" / "final.pt")["state"]["model"]
    assert a.keys() == b.keys() and all(torch.equal(a[k], b[k]) for k in a)


def test_multirun_of_two_trainings_writes_one_sweep_folder(tmp_path):
    sweep = tmp_path / "sweep"
    assert main(["train", "-m", "seed=0,1", *TINY, "max_iterations=1", f"run_dir={sweep}"]) == 0
    listing = yaml.safe_load((sweep / "multirun.yaml").read_text())
    assert [job["run_dir"] for job in listing["jobs"]] == [str(sweep / "0"), str(sweep / "1")]
    seeds = [load_checkpoint(sweep / k / "checkpoints" / "final.pt")["state"]["config"]["seed"] for k in ("0", "1")]
    assert seeds == [0, 1]
    first = load_checkpoint(sweep / "0" / "checkpoints" / "final.pt")["state"]["model"]
    second = load_checkpoint(sweep / "1" / "checkpoints" / "final.pt")["state"]["model"]
    assert any(not torch.equal(first[k], second[k]) for k in first)  # two seeds, two different runs
    # a sweep into a folder that already holds one is refused before any job runs
    assert main(["train", "-m", "seed=0,1", *TINY, "max_iterations=1", f"run_dir={sweep}"]) == 2


def test_multirun_checks_every_job_before_making_a_folder(tmp_path, capsys):
    sweep = tmp_path / "sweep"
    assert main(["train", "-m", "seed=0,-1", *TINY, f"run_dir={sweep}"]) == 2
    assert "seed" in capsys.readouterr().err and not sweep.exists()


def test_shipped_conf_is_a_valid_starting_point_for_a_copy(tmp_path, capsys):
    shutil.copy(CONF_DIR / "evaluate.yaml", tmp_path / "evaluate.yaml")
    assert main(["evaluate", "--cfg", "job"]) == 0
    shipped = capsys.readouterr().out
    assert main(["evaluate", "--config-dir", str(tmp_path), "--config-name", "evaluate", "--cfg", "job"]) == 0
    assert capsys.readouterr().out == shipped and "first_order@teacher" in shipped
