"""Weight averaging of a run's tail checkpoints (torchrl_suas.models.averaging, tools/average_checkpoints.py) and
scoring a policy against every checkpoint of its run (tools/score_against_checkpoints.py)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from torchrl_suas.analysis.tables import write_csv
from torchrl_suas.envs import AirspaceEnv
from torchrl_suas.io.checkpoint import CheckpointError, load_checkpoint, run_checkpoints, save_checkpoint
from torchrl_suas.models.averaging import average_checkpoints, average_state_dicts, tail_checkpoints
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.recipes.train import TrainConfig
from torchrl_suas.recipes.train import run as train_run
from torchrl_suas.runs.config import parse_config

from tiny import TINY, load_tool


def test_the_average_is_the_mean_of_each_float_entry_by_hand():
    a = {"w": torch.tensor([[1.0, -2.0]]), "b": torch.tensor(0.5), "n": torch.tensor(3)}
    b = {"w": torch.tensor([[3.0, 4.0]]), "b": torch.tensor(1.5), "n": torch.tensor(3)}
    c = {"w": torch.tensor([[5.0, 1.0]]), "b": torch.tensor(-0.5), "n": torch.tensor(3)}
    out = average_state_dicts([a, b, c])
    assert torch.allclose(out["w"], torch.tensor([[3.0, 1.0]]))  # (1+3+5)/3, (-2+4+1)/3
    assert torch.allclose(out["b"], torch.tensor(0.5))  # (0.5+1.5-0.5)/3
    assert out["n"].dtype == torch.int64 and int(out["n"]) == 3
    assert torch.equal(a["w"], torch.tensor([[1.0, -2.0]]))  # the sources are left as they were


def test_state_dicts_that_do_not_share_one_architecture_are_refused():
    a = {"w": torch.zeros(2), "n": torch.tensor(1)}
    with pytest.raises(ValueError, match="keys"):
        average_state_dicts([a, {"v": torch.zeros(2), "n": torch.tensor(1)}])
    with pytest.raises(ValueError, match="w: shape"):
        average_state_dicts([a, {"w": torch.zeros(3), "n": torch.tensor(1)}])
    with pytest.raises(ValueError, match="n: a non-floating entry differs"):
        average_state_dicts([a, {"w": torch.zeros(2), "n": torch.tensor(2)}])
    with pytest.raises(ValueError, match="not finite"):
        average_state_dicts([a, {"w": torch.tensor([1.0, float("inf")]), "n": torch.tensor(1)}])
    with pytest.raises(ValueError, match="no state dicts"):
        average_state_dicts([])


@settings(max_examples=40, deadline=None)
@given(st.lists(st.lists(st.floats(-1e3, 1e3), min_size=3, max_size=3), min_size=1, max_size=6))
def test_the_average_lies_between_the_extremes_and_ignores_the_order(rows):
    states = [{"w": torch.tensor(r, dtype=torch.float64)} for r in rows]
    out = average_state_dicts(states)["w"]
    stacked = torch.stack([s["w"] for s in states])
    assert torch.allclose(out, stacked.mean(0), atol=1e-9)
    assert (out >= stacked.min(0).values - 1e-9).all() and (out <= stacked.max(0).values + 1e-9).all()
    assert torch.allclose(average_state_dicts(states[::-1])["w"], out, atol=1e-9)


def test_the_tail_rule_keeps_the_last_fraction_of_the_run():
    found = [(10, "a"), (20, "b"), (30, "c"), (40, "d")]
    assert tail_checkpoints(found, 0.5) == [(20, "b"), (30, "c"), (40, "d")]  # iteration >= 20
    assert tail_checkpoints(found, 0.2) == [(40, "d")]  # >= 32
    assert tail_checkpoints(found, 1.0) == found
    for bad in (0, -0.1, 1.5):
        with pytest.raises(ValueError, match="fraction"):
            tail_checkpoints(found, bad)
    with pytest.raises(ValueError, match="no checkpoints"):
        tail_checkpoints([], 0.5)


def test_the_averaged_checkpoint_of_a_run_loads_as_a_policy(tmp_path, capsys):
    run_dir = tmp_path / "run"
    train_run(parse_config(TrainConfig, [f"run_dir={run_dir}", *TINY, "max_iterations=6", "checkpoint_every=2"]))
    found = run_checkpoints(run_dir)
    assert [i for i, _ in found] == [2, 4, 6]
    tool = load_tool("average_checkpoints")
    out = tmp_path / "swa.pt"
    capsys.readouterr()
    assert tool.main(["--run", str(run_dir), "--out", str(out), "--fraction", "0.5"]) == 0
    printed = capsys.readouterr().out.splitlines()
    assert printed == ["averaged iterations: 4 6", str(out)]  # iteration >= 3
    payload = load_checkpoint(out)
    sources = [load_checkpoint(p)["state"]["model"] for _, p in found[1:]]
    for key, value in payload["state"]["model"].items():
        if torch.is_floating_point(value):
            assert torch.allclose(value, (sources[0][key] + sources[1][key]) / 2, atol=1e-6), key
    assert payload["state"]["averaged"]["iterations"] == [4, 6]
    assert payload["state"]["counters"] == load_checkpoint(found[-1][1])["state"]["counters"]
    assert "optimizer" not in payload["state"]  # a policy, not a run to resume
    model = load_actor_critic(out, AirspaceEnv(batch_size=[2]))
    assert model is not None
    # averaging one checkpoint gives its weights back
    single = average_checkpoints([found[-1][1]], tmp_path / "one.pt")
    for key, value in load_checkpoint(single)["state"]["model"].items():
        assert torch.equal(value, load_checkpoint(found[-1][1])["state"]["model"][key])
    # bad input: one line naming the argument, exit 2, nothing written
    assert tool.main(["--run", str(run_dir), "--out", str(out)]) == 2
    assert "--out" in capsys.readouterr().err
    assert tool.main(["--run", str(tmp_path / "missing"), "--out", str(tmp_path / "x.pt")]) == 2
    assert "--run" in capsys.readouterr().err and not (tmp_path / "x.pt").exists()
    assert tool.main(["--run", str(run_dir), "--out", str(tmp_path / "y.pt"), "--fraction", "0"]) == 2
    assert "--fraction" in capsys.readouterr().err and not (tmp_path / "y.pt").exists()


def test_checkpoints_of_different_models_are_refused(tmp_path):
    state = {"model": {"w": torch.zeros(2)}}
    a = save_checkpoint(tmp_path / "a.pt", state, metadata={"recipe": "train", "model": {"hidden": 16}})
    b = save_checkpoint(tmp_path / "b.pt", state, metadata={"recipe": "train", "model": {"hidden": 32}})
    with pytest.raises(CheckpointError, match="model.hidden"):
        average_checkpoints([a, b], tmp_path / "out.pt")
    c = save_checkpoint(tmp_path / "c.pt", {"other": 1}, metadata={"recipe": "train", "model": {"hidden": 16}})
    with pytest.raises(CheckpointError, match="no 'model' state"):
        average_checkpoints([a, c], tmp_path / "out.pt")
    assert not Path(tmp_path / "out.pt").exists()


# ------------------------------------------------ scoring a policy against a run's checkpoints
def _sweep(folder: Path, rows: dict, config: dict) -> Path:
    """An evaluate folder with ``strongest.csv`` rows ``{(policy, R, mode): (nmac, delay)}``, and
    ``episodes.csv`` rows of attack ``other``: two episodes per cell, with 0 and nmac NMACs (mean nmac / 2)."""
    folder.mkdir(parents=True)
    write_csv(folder / "strongest.csv", [{"policy": p, "train_seed": "", "R": r, "action_mode": m,
                                          "strongest_attack": "first_order@teacher", "nmac_events": n,
                                          "mean_delay": d} for (p, r, m), (n, d) in rows.items()])
    write_csv(folder / "episodes.csv", [{"policy": p, "train_seed": "", "R": r, "action_mode": m, "attack": "other",
                                         "episode": e, "nmac_events": n * e, "min_separation": 100.0,
                                         "completed_flights": 10.0, "mean_delay": d}
                                        for (p, r, m), (n, d) in rows.items() for e in (0, 1)])
    (folder / "config.yaml").write_text(yaml.safe_dump(config))
    return folder


def test_a_policy_is_scored_by_the_selection_rule_against_every_checkpoint_by_hand(tmp_path, capsys):
    config = {"eval_seed": 70000, "episodes": 16, "corruption_probs": [0.0, 0.95], "teacher": "t",
              "attacks": ["first_order@teacher"], "action_modes": ["greedy", "sampled"]}
    cells = [(0.0, "greedy"), (0.0, "sampled"), (0.95, "greedy"), (0.95, "sampled")]
    nmac = {"swa": [0, 0, 8, 6], "it10": [1, 0, 3, 4], "it20": [0, 0, 2, 2]}  # scores 3.5, 2.0, 1.0
    _sweep(tmp_path / "swa", {("swa", r, m): (n, -10) for (r, m), n in zip(cells, nmac["swa"])}, config)
    sel = tmp_path / "sel"
    _sweep(sel / "validation", {(p, r, m): (n, -10) for p in ("it10", "it20") for (r, m), n in zip(cells, nmac[p])},
           config)
    write_csv(sel / "selection.csv", [{"iteration": 10, "score": 2.0, "chosen": 0},
                                      {"iteration": 20, "score": 1.0, "chosen": 1}])
    tool = load_tool("score_against_checkpoints")
    assert tool.main(["--label", "swa", f"seed0={tmp_path / 'swa'},{sel}"]) == 0
    out = capsys.readouterr().out
    assert "| seed0 | 3.50 | 1.00 | 1.50 | 1.00 | 1.00 | 3 of 3 |" in out
    assert "| mean | 3.50 | 1.00 | 1.50 | 1.00 | 1.00 | |" in out
    assert "below the last checkpoint in 0 of 1 runs" in out
    # under one attack of the suite: every score from episodes.csv (here half the strongest's)
    assert tool.main(["--attack", "other", "--label", "swa", f"seed0={tmp_path / 'swa'},{sel}"]) == 0
    out = capsys.readouterr().out
    assert "| seed0 | 1.75 | 0.50 | 0.75 | 0.50 | 0.50 | 3 of 3 |" in out and "mean of other's NMAC" in out
    assert tool.main(["--attack", "pgd", "--label", "swa", f"seed0={tmp_path / 'swa'},{sel}"]) == 2
    assert "no rows of attack 'pgd'" in capsys.readouterr().err
    # a sweep on other traffic, a missing file or a malformed item: one line, exit 2
    (tmp_path / "swa" / "config.yaml").write_text(yaml.safe_dump({**config, "eval_seed": 1}))
    assert tool.main(["--label", "swa", f"seed0={tmp_path / 'swa'},{sel}"]) == 2
    assert "seed0: eval_seed is 1" in capsys.readouterr().err
    assert tool.main(["--label", "swa", f"seed0={tmp_path / 'nope'},{sel}"]) == 2
    assert "seed0: no" in capsys.readouterr().err
    assert tool.main(["--label", "swa", "seed0"]) == 2
    assert "NAME=SWEEP,SELECTION" in capsys.readouterr().err
