"""Evaluation recipe and CLI: output files, batching over R, config errors before work."""

import csv
import json

import pytest

from torchrl_suas.cli import main
from torchrl_suas.recipes.config import ConfigError, parse_config
from torchrl_suas.recipes.evaluate import EvalConfig, run, summarise


def test_evaluate_writes_outputs(tmp_path):
    cfg = parse_config(EvalConfig, [f"run_dir={tmp_path}", "episodes=3", "env.horizon=60", "progress=false",
                                    "policies=[no_control,random]", "max_batch=2",
                                    "corruption_probs=[0.0]"])
    out = run(cfg)
    for name in ("config.yaml", "episodes.csv", "episodes.json", "summary.csv", "summary.md", "fig3_safety_vs_R.png"):
        assert (tmp_path / name).is_file(), name
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    assert len(rows) == 6 and {r["policy"] for r in rows} == {"no_control", "random"}
    assert {"nmac_events", "min_separation", "nmac_time", "completed_flights", "mean_delay"} <= set(rows[0])
    assert json.loads((tmp_path / "episodes.json").read_text())[0]["episode"] == 0
    assert len(out["summary"]) == 2
    assert "horizon: 60" in (tmp_path / "config.yaml").read_text()


def test_evaluation_is_deterministic(tmp_path):
    args = ["episodes=2", "env.horizon=80", "progress=false", "policies=[random]", "plot=false",
            "corruption_probs=[0.0,1.0]"]
    a = run(parse_config(EvalConfig, args + [f"run_dir={tmp_path / 'a'}"]))["summary"]
    b = run(parse_config(EvalConfig, args + [f"run_dir={tmp_path / 'b'}"]))["summary"]
    assert a == b


def test_parallel_evaluation_equals_serial(tmp_path):
    """Rollouts (two per policy here: 4 episodes in chunks of 3 and 1) spread over processes."""
    args = ["episodes=2", "env.horizon=80", "progress=false", "policies=[nominal,random]", "plot=false",
            "corruption_probs=[0.0,1.0]", "max_batch=3"]
    serial = run(parse_config(EvalConfig, args + ["workers=1", f"run_dir={tmp_path / 's'}"]))["summary"]
    parallel = run(parse_config(EvalConfig, args + ["workers=2", f"run_dir={tmp_path / 'p'}"]))["summary"]
    assert parallel == serial and [s["policy"] for s in parallel] == ["nominal"] * 2 + ["random"] * 2


def test_default_config_is_the_shipped_sweep():
    """The README's main job: shipped nominal and robust, the paper's R grid, the nominal teacher."""
    cfg = parse_config(EvalConfig, [])
    assert cfg.policies == ["nominal", "robust"] and cfg.teacher == "nominal" and cfg.attack == "first_order"
    assert cfg.corruption_probs == [round(0.05 * i, 2) for i in range(21)]
    assert 21 * cfg.episodes <= cfg.max_batch  # one batched rollout per policy
    assert parse_config(EvalConfig, ["policy=robust"]).policies == ["robust"]
    with pytest.raises(ConfigError, match="policies"):
        parse_config(EvalConfig, ["policy=nope"])


def test_summary_statistics_by_hand():
    rows = [{"policy": "p", "R": 0.0, "episode": e, "nmac_events": x, "min_separation": 100.0 + x,
             "nmac_time": 0.0, "los_events": 0.0, "completed_flights": 1.0, "mean_delay": float("nan")}
            for e, x in enumerate([1.0, 3.0])]
    (s,) = summarise(rows)
    assert s["nmac_events_mean"] == 2.0 and s["nmac_events_std"] == 1.0
    assert s["nmac_events_sem"] == pytest.approx(2 ** 0.5 / 2 ** 0.5)  # sample std sqrt(2), / sqrt(2)
    assert s["mean_delay_mean"] != s["mean_delay_mean"]  # all NaN -> NaN, not 0


@pytest.mark.parametrize("override, key", [("episods=3", "episods"), ("episodes=0", "episodes"),
                                           ("corruption_probs=[1.5]", "corruption_probs"),
                                           ("env.horzon=10", "env.horzon"), ("env.nmac_radius=600", "env.detection_radius"),
                                           ("policies=[nope]", "policies"), ("logger.backend=tb", "logger.backend"),
                                           ("episodes", "override")])
def test_config_errors_name_the_key(override, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        parse_config(EvalConfig, [override])


def test_cli_reports_config_error_with_status_2(capsys, tmp_path):
    assert main(["evaluate", "episods=1", f"run_dir={tmp_path}"]) == 2
    assert "episods" in capsys.readouterr().err
    assert not (tmp_path / "config.yaml").exists()  # no work started
    assert main(["nope"]) == 2
    assert main(["--help"]) == 0 and "evaluate" in capsys.readouterr().out
