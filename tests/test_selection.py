"""Checkpoint selection on validation traffic (torchrl_suas.evaluation.selection, tools/select_checkpoint.py)."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from torchrl_suas.analysis.tables import read_episodes_csv, write_csv
from torchrl_suas.evaluation.selection import (candidate_iteration, candidate_label, read_selection, select,
                                               selection_folders, validation_scores)
from torchrl_suas.io.checkpoint import load_checkpoint, run_checkpoints
from torchrl_suas.io.logs import training_log_summary
from torchrl_suas.pretrained import training_log
from torchrl_suas.recipes.train import TrainConfig
from torchrl_suas.recipes.train import run as train_run
from torchrl_suas.runs.config import parse_config

from tiny import TINY, load_tool


def row(iteration, r, mode, nmac, delay):
    """One ``strongest.csv`` row as ``csv.DictReader`` gives it (strings)."""
    return {"policy": candidate_label(iteration), "train_seed": "", "R": str(r), "action_mode": mode,
            "strongest_attack": "first_order@teacher", "nmac_events": str(nmac), "mean_delay": str(delay),
            "completed_flights": "10", "min_separation": "100", "episodes": "16"}


def table(values):
    """``{iteration: ((nmac greedy R=0, sampled R=0, greedy R=0.95, sampled R=0.95), (delay greedy, sampled at R=0))}``."""
    rows = []
    for it, ((g0, s0, g1, s1), (dg, ds)) in values.items():
        rows += [row(it, 0.0, "greedy", g0, dg), row(it, 0.0, "sampled", s0, ds),
                 row(it, 0.95, "greedy", g1, dg + 5), row(it, 0.95, "sampled", s1, ds + 5)]
    return rows


def test_the_score_is_the_mean_strongest_nmac_over_cells_and_the_delay_is_read_at_the_smallest_r():
    scores = validation_scores(table({12: ((0.0, 0.5, 4.0, 3.5), (10.0, 40.0)),
                                      24: ((0.25, 0.25, 2.0, 1.5), (-20.0, 70.0))}))
    assert [s["iteration"] for s in scores] == [12, 24]
    assert scores[0]["score"] == pytest.approx((0.0 + 0.5 + 4.0 + 3.5) / 4)  # 2.0
    assert scores[1]["score"] == pytest.approx((0.25 + 0.25 + 2.0 + 1.5) / 4)  # 1.0
    assert scores[1]["nmac/greedy/R=0.95"] == 2.0 and scores[1]["nmac/sampled/R=0"] == 0.25
    assert (scores[1]["delay/greedy"], scores[1]["delay/sampled"]) == (-20.0, 70.0)  # R = 0, not R = 0.95


def test_the_safest_efficient_candidate_wins():
    # 24 is the safest (score 1.0) but its sampled delay 70 s > 60 s: 36 (score 1.5) wins over 12 (2.0)
    scores = validation_scores(table({12: ((0.0, 0.5, 4.0, 3.5), (10.0, 40.0)),
                                      24: ((0.25, 0.25, 2.0, 1.5), (-20.0, 70.0)),
                                      36: ((0.0, 0.0, 3.0, 3.0), (60.0, 59.0))}))
    chosen, fallback = select(scores, max_delay=60.0)
    assert (chosen["iteration"], fallback) == (36, False)
    assert select(scores, max_delay=100.0)[0]["iteration"] == 24


def test_without_an_efficient_candidate_the_safest_of_all_wins_and_says_so():
    scores = validation_scores(table({12: ((1.0, 1.0, 5.0, 5.0), (90.0, 80.0)),
                                      24: ((0.0, 0.0, 2.0, 2.0), (61.0, math.nan))}))
    assert select(scores, max_delay=60.0) == (scores[1], True)


def test_a_nan_delay_is_not_efficient_and_ties_go_to_the_later_iteration():
    scores = validation_scores(table({12: ((0.0, 0.0, 2.0, 2.0), (0.0, 0.0)),
                                      24: ((0.0, 0.0, 2.0, 2.0), (0.0, 0.0)),
                                      36: ((0.0, 0.0, 1.0, 1.0), (0.0, math.nan))}))
    assert select(scores)[0]["iteration"] == 24


def test_candidates_with_different_cells_and_bad_labels_are_refused():
    rows = table({12: ((0.0, 0.0, 2.0, 2.0), (0.0, 0.0)), 24: ((0.0, 0.0, 2.0, 2.0), (0.0, 0.0))})
    with pytest.raises(ValueError, match="it24 has cells"):
        validation_scores(rows[:-1])
    with pytest.raises(ValueError, match="'nominal' is not a candidate label"):
        validation_scores([dict(rows[0], policy="nominal")])
    assert candidate_iteration(candidate_label(83)) == 83


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.lists(st.floats(0, 20), min_size=4, max_size=4), st.floats(-100, 200),
                          st.floats(-100, 200)), min_size=1, max_size=8))
def test_the_choice_is_an_eligible_minimum(candidates):
    """Property: the chosen score is the least among the efficient candidates (or among all when none
    is efficient), and a later candidate with the same score would have been chosen instead."""
    values = {12 * (i + 1): (tuple(n), (dg, ds)) for i, (n, dg, ds) in enumerate(candidates)}
    scores = validation_scores(table(values))
    chosen, fallback = select(scores, max_delay=60.0)
    eligible = [s for s in scores if s["delay/greedy"] <= 60 and s["delay/sampled"] <= 60]
    pool = scores if fallback else eligible
    assert fallback == (not eligible)
    assert chosen in pool and chosen["score"] == min(s["score"] for s in pool)
    assert all(s["score"] > chosen["score"] for s in pool if s["iteration"] > chosen["iteration"])


# ------------------------------------------------------------------------------------ the tool
EVAL = ["env.horizon=40", "env.n_slots=8", "env.min_headway=2", "env.arrival_rate=0.3", "bootstrap_reps=100",
        "max_batch=4", "device=cpu"]


def test_the_tool_evaluates_every_checkpoint_on_validation_traffic_and_prints_the_choice(tmp_path, capsys):
    run_dir = tmp_path / "nominal"
    train_run(parse_config(TrainConfig, [f"run_dir={run_dir}", *TINY, "max_iterations=4", "checkpoint_every=2"]))
    found = run_checkpoints(run_dir)
    # the final checkpoint, written at the last periodic one's iteration, stands for it
    assert [(i, p.name) for i, p in found] == [(2, "iter_000002.pt"), (4, "final.pt")]
    # a periodic checkpoint's log summary (what ship_policy.py records) stops at its step
    step = load_checkpoint(found[0][1])["state"]["counters"]["agent_transitions"]
    assert training_log_summary(run_dir, up_to=step)["train/iteration"] == (1 + 2) / 2
    assert training_log_summary(run_dir)["train/iteration"] == (1 + 2 + 3 + 4) / 4
    assert training_log(found[0][1])["train/iteration"] == 1.5  # a report's view of that checkpoint
    tool = load_tool("select_checkpoint")
    args = ["--run", str(run_dir), "--teacher", str(run_dir), "--eval-seed", "900", "--episodes", "2",
            "--corruption-probs", "0", "0.9", "--attacks", "[first_order@teacher,pgd@policy_critic]",
            "--out", str(tmp_path / "sel"), "--set", *EVAL]
    assert tool.main(args) == 0
    printed = capsys.readouterr().out.strip().splitlines()
    with (tmp_path / "sel" / "selection.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [int(r["iteration"]) for r in rows] == [2, 4]
    best = min(rows, key=lambda r: (float(r["score"]), -int(r["iteration"])))
    efficient = [r for r in rows if float(r["delay/greedy"]) <= 60 and float(r["delay/sampled"]) <= 60]
    if efficient:
        best = min(efficient, key=lambda r: (float(r["score"]), -int(r["iteration"])))
    assert printed[-1] == best["path"]
    config = yaml.safe_load((tmp_path / "sel" / "validation" / "config.yaml").read_text())
    assert config["eval_seed"] == 900 and config["attacks"] == ["first_order@teacher", "pgd@policy_critic"]
    curves = load_tool("selection_curves")
    assert read_selection(tmp_path / "sel")[1] == int(best["iteration"])
    assert curves.main(["--out", str(tmp_path / "fig.png"), f"seed0={tmp_path / 'sel'}"]) == 0
    assert (tmp_path / "fig.png").stat().st_size > 0
    assert curves.main(["--out", str(tmp_path / "fig2.png"), f"seed0={tmp_path}"]) == 2
    assert "no validation/summary.csv" in capsys.readouterr().err
    # the split-half study reads the validation sweep's episodes (2 here: halves of one episode)
    assert load_tool("selection_reliability").main(["--splits", "2", f"seed0={tmp_path / 'sel'}",
                                                "--held-out", f"seed0={tmp_path / 'sel'}"]) == 0
    assert "transfer: held-out scores of the validation choice" in capsys.readouterr().out
    # a second call reuses the finished validation sweep; a run with other checkpoints is swept again
    assert tool.main(args) == 0
    assert "up to date" in capsys.readouterr().err
    (run_dir / "checkpoints" / "iter_000002.pt").unlink()
    assert tool.main(args) == 0
    assert "the recorded config differs" in capsys.readouterr().err
    with (tmp_path / "sel" / "selection.csv").open() as f:
        assert [int(r["iteration"]) for r in csv.DictReader(f)] == [4]
    assert tool.main(["--run", str(tmp_path / "missing"), *args[2:]]) == 2
    assert "has no checkpoints" in capsys.readouterr().err


def test_reselection_keeps_the_checkpoints_a_sparser_run_would_have_by_hand(tmp_path, capsys):
    """``tools/reselect_checkpoint.py``: candidates 10-40 and the final 45 score 5, 3, 1, 2 and 0.5, the
    final one too slow (90 s). The full rule picks 30; every 20 keeps 20, 40 and 45 and picks 40; every
    1000 keeps the final one alone, ineligible, chosen as the fallback. Bad input: exit 2, no --out."""
    from torchrl_suas.evaluation.selection import write_selection

    scores = {10: 5.0, 20: 3.0, 30: 1.0, 40: 2.0, 45: 0.5}
    rows = table({it: ((v,) * 4, (90.0 if it == 45 else 10.0, 10.0)) for it, v in scores.items()})
    source = tmp_path / "sel"
    found = [(it, Path(f"run/checkpoints/iter_{it:06d}.pt")) for it in scores]
    (source / "validation").mkdir(parents=True)
    assert write_selection(source, "run", 900, found, rows)[0]["iteration"] == 30
    write_csv(source / "validation" / "strongest.csv", rows)
    tool = load_tool("reselect_checkpoint")
    assert tool.main(["--from", str(source), "--every", "20", "--out", str(tmp_path / "every20")]) == 0
    assert capsys.readouterr().out.strip().splitlines()[-1] == "run/checkpoints/iter_000040.pt"
    with (tmp_path / "every20" / "selection.csv").open() as f:
        kept = [(int(r["iteration"]), r["chosen"]) for r in csv.DictReader(f)]
    assert kept == [(20, "0"), (40, "1"), (45, "0")]
    assert (tmp_path / "every20" / "selection.md").read_text().startswith("run: run\neval_seed: 900\n")
    assert tool.main(["--from", str(source), "--every", "1000", "--out", str(tmp_path / "final")]) == 0
    assert capsys.readouterr().out.strip().endswith("iter_000045.pt")
    assert "chosen among all" in (tmp_path / "final" / "selection.md").read_text()
    for args, message in ((["--every", "0"], "--every: must be >= 1"),
                          (["--every", "20", "--from", str(tmp_path)], "--from: no"),
                          (["--every", "20", "--out", str(tmp_path / "every20")], "exists and is not empty")):
        argv = ["--from", str(source), "--out", str(tmp_path / "bad"), *args]
        with pytest.raises(SystemExit) as exit_:
            tool.main(argv)
        assert exit_.value.code == 2 and message in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


# ------------------------------------------------------------ the split-half study of the rule
def _validation_folder(folder: Path, nmac) -> Path:
    """A ``select_checkpoint.py --out`` folder whose validation sweep has the episode NMAC counts
    ``nmac(iteration, R, mode, attack, episode)``: 4 episodes, R in {0, 0.95}, two attacks, delay 0."""
    (folder / "validation").mkdir(parents=True)
    (folder / "validation" / "config.yaml").write_text("attacks:\n- a@teacher\n- b@policy_critic\n")
    with (folder / "validation" / "episodes.csv").open("w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["policy", "train_seed", "R", "action_mode", "attack", "episode", "nmac_events",
                         "min_separation", "completed_flights", "mean_delay"])
        for it in (10, 20):
            for r in (0.0, 0.95):
                for mode in ("greedy", "sampled"):
                    for attack in ("a@teacher", "b@policy_critic"):
                        for e in range(4):
                            writer.writerow([candidate_label(it), 0, r, mode, attack, e, nmac(it, r, mode, attack, e),
                                             100, 10, 0.0])
    return folder


def test_split_half_study_scores_each_rule_on_the_held_out_half(tmp_path, capsys):
    # it10 is always safe; it20 has 1 NMAC/episode at R = 0.95 under attack b only
    folder = _validation_folder(tmp_path / "sel", lambda it, r, mode, attack, e:
                                float(it == 20 and r == 0.95 and attack == "b@policy_critic"))
    tool = load_tool("selection_reliability")
    rows = read_episodes_csv(folder / "validation" / "episodes.csv")
    out = tool.study(rows, tool.attack_order(folder / "validation" / "config.yaml"), splits=5, windows=[0, 1],
                     max_delay=60.0, rng=np.random.default_rng(0))
    # it20's score on any half: (0 + 0 + 1 + 1) / 4 cells; w0 picks it10; w1 smooths both to 0.25 and the
    # tie goes to the later it20; last is it20; random the mean of both; the ranking agrees on both halves
    assert out == pytest.approx({"candidates": 2.0, "episodes": 4.0, "rho": 1.0, "w0": 0.0, "agree": 1.0, "w1": 0.5,
                                 "last": 0.5, "random": 0.25, "oracle": 0.0})
    assert tool.main(["--splits", "3", "--out", str(tmp_path / "t.csv"), f"seed0={folder}"]) == 0
    assert "| mean | 2 | 4 | 1.000 | 0.000 |" in capsys.readouterr().out
    assert (tmp_path / "t.csv").read_text().splitlines()[0].startswith("run,candidates,episodes,rho,w0")
    # the transfer table: validation scores 1, 2, 3 (it10 chosen) against held-out 2, 1, 3
    val, out = {10: 1.0, 20: 2.0, 30: 3.0}, {10: 2.0, 20: 1.0, 30: 3.0}
    assert tool.transfer(val, 10, out) == pytest.approx({"candidates": 3.0, "rho": 0.5, "chosen": 2.0, "last": 3.0,
                                                     "random": 2.0, "oracle": 1.0})
    with pytest.raises(ValueError, match="iterations"):
        tool.transfer(val, 10, {10: 2.0, 20: 1.0})
    assert selection_folders([f"seed0={folder}"], ("validation/config.yaml",)) == [("seed0", folder)]
    for item in (f"={folder}", "seed0", f"seed0={tmp_path}"):
        with pytest.raises(ValueError, match="no validation/config.yaml"):
            selection_folders([item], ("validation/config.yaml",))
    (tmp_path / "ho").mkdir()
    write_csv(tmp_path / "ho" / "selection.csv",
              [{"iteration": i, "score": v, "chosen": int(i == 20)} for i, v in out.items()])
    assert read_selection(tmp_path / "ho") == (out, 20)
    assert tool.main(["--splits", "2", f"seed0={folder}", "--held-out", f"seed0={tmp_path / 'ho'}"]) == 2
    assert "no selection.csv (needed by --held-out)" in capsys.readouterr().err
    assert tool.main(["--splits", "2", f"seed0={folder}", "--held-out", f"seed1={tmp_path / 'ho'}"]) == 2
    assert "no run labelled 'seed1'" in capsys.readouterr().err
    assert tool.main(["--splits", "0", f"seed0={folder}"]) == 2
    assert tool.main([f"seed0={tmp_path}"]) == 2
    assert "no validation/episodes.csv" in capsys.readouterr().err


@settings(max_examples=25, deadline=None)
@given(st.lists(st.integers(0, 3), min_size=64, max_size=64), st.integers(0, 3))
def test_no_rule_beats_the_oracle_on_the_held_out_half(counts, window):
    """Property: per split, the oracle is the least held-out score, so its mean is at most every rule's."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        episode_rows = iter(counts)  # one count per written row: 2 checkpoints x 2 R x 2 modes x 2 attacks x 4 episodes
        folder = _validation_folder(Path(tmp) / "sel", lambda *key: float(next(episode_rows)))
        tool = load_tool("selection_reliability")
        out = tool.study(read_episodes_csv(folder / "validation" / "episodes.csv"), ["a@teacher", "b@policy_critic"],
                         splits=4, windows=[0, window], max_delay=60.0, rng=np.random.default_rng(1))
    assert all(out["oracle"] <= out[k] + 1e-12 for k in ("w0", f"w{window}", "last", "random"))
    assert 0.0 <= out["agree"] <= 1.0
