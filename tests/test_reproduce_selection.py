"""Checkpoint selection as a ``reproduce`` stage (``selection.enabled``, the preset ``tuned_warm_d005_sel``)."""

import csv
import json

import pytest

from torchrl_suas.evaluation.selection import select, validation_scores
from torchrl_suas.analysis.tables import read_results_csv
from torchrl_suas.io.checkpoint import run_checkpoints
from torchrl_suas.recipes.reproduce import ReproduceConfig, run
from torchrl_suas.runs.config import ConfigError, parse_config, to_dict, with_added_defaults

QUICK_SELECTION = ["preset=quick", "progress=false", "variants=[]", "selection.enabled=true", "selection.episodes=1",
                   "selection.corruption_probs=[0.95]", "robust_train.checkpoint_every=1", "episodes=1",
                   "corruption_probs=[0,1]"]


def test_reproduce_sweeps_the_checkpoint_chosen_on_validation_traffic(tmp_path):
    out = run(parse_config(ReproduceConfig, [*QUICK_SELECTION, f"run_dir={tmp_path}"]))
    assert [s["stage"] for s in out["stages"]] == ["seed0/nominal", "seed0/robust", "seed0/select_robust", "seed0/eval"]
    folder = tmp_path / "seed0" / "select_robust"
    found = run_checkpoints(tmp_path / "seed0" / "robust")
    assert len(found) >= 2  # periodic checkpoints and the final one
    # the validation sweep: every checkpoint, the selection traffic and suite, both action modes
    validation = out["stages"][2]["spec"]
    assert validation["policies"] == [str(p) for _, p in found]
    assert validation["labels"] == [f"it{i}" for i, _ in found]
    assert (validation["eval_seed"], validation["episodes"], validation["corruption_probs"]) == (70_000, 1, [0.95])
    assert validation["attacks"] == ["first_order@teacher", "first_order@policy_critic"]
    assert validation["action_modes"] == ["greedy", "sampled"]
    # the rule's choice, recomputed from the sweep, is what the test sweep evaluates
    chosen, _ = select(validation_scores(read_results_csv(folder / "validation" / "strongest.csv")))
    rows = list(csv.DictReader(open(folder / "selection.csv")))
    assert [int(r["iteration"]) for r in rows] == [i for i, _ in found]
    assert [int(r["iteration"]) for r in rows if r["chosen"] == "1"] == [chosen["iteration"]]
    path = str(dict(found)[chosen["iteration"]])
    assert out["stages"][2]["result"]["checkpoint"] == path
    assert out["stages"][2]["result"]["selected_iteration"] == chosen["iteration"]
    test = out["stages"][3]["spec"]
    assert test["labels"] == ["nominal", "robust"] and test["policies"][1] == path and test["eval_seed"] == 20_000
    assert "## Checkpoint selection on validation traffic" in (tmp_path / "report.md").read_text()
    # the same command again: every stage up to date, the same choice
    again = run(parse_config(ReproduceConfig, [*QUICK_SELECTION, f"run_dir={tmp_path}"]))
    assert [s["finished"] for s in again["stages"]] == [s["finished"] for s in out["stages"]]
    assert again["stages"][2]["result"]["checkpoint"] == path


@pytest.mark.parametrize("preset, suffix, reproduced_from", [
    ("tuned_warm_d005_sel", "_warm_d005_sel_tuned", 10), ("tuned_warm_d005_x2_sel", "_warm_d005_x2_sel_tuned", 14)])
def test_the_preset_trains_and_selects_as_the_shipped_selected_runs(preset, suffix, reproduced_from):
    """Each selection preset is the procedure of its shipped ``<policy><suffix>[_seed<k>]``: the same
    phase-2 configs (up to where they ran). Seeds before ``reproduced_from`` were
    trained by ``robust`` and selected by ``tools/select_checkpoint.py`` with the validation sweep their
    ``command`` records; later seeds by ``reproduce preset=<preset>`` itself (teacher: the run's own
    phase-1 stage)."""
    from torchrl_suas.experiments.pipeline import PHASES, training_overrides
    from torchrl_suas.experiments.reproduction import SELECTION_DEFAULTS, phase2_common, phase2_jobs, shipped_seeds
    from torchrl_suas.pretrained import shipped_path

    cfg = parse_config(ReproduceConfig, [f"preset={preset}"])
    schema = PHASES["robust"][0]
    seeds = shipped_seeds(preset)
    assert seeds[:10] == list(range(10)) and len(seeds) > reproduced_from
    assert cfg.resolved_selection() == {**SELECTION_DEFAULTS, "enabled": True}
    for k in seeds:
        teacher = "nominal_tuned" + (f"_seed{k}" if k else "")
        by_reproduce = k >= reproduced_from
        where = ("run_dir", "resume", "threads", "progress") + (("teacher",) if by_reproduce else ())
        for name in ("robust", "neither"):
            meta = json.loads(shipped_path(f"{name}{suffix}" + (f"_seed{k}" if k else ""))
                              .with_suffix(".json").read_text())
            stage = to_dict(parse_config(schema, training_overrides(
                "x", phase2_jobs(cfg, {"nominal": teacher})[name], phase2_common(cfg, k))))
            shipped = with_added_defaults(meta["config"], schema)
            assert {f: v for f, v in stage.items() if f not in where} == \
                {f: v for f, v in shipped.items() if f not in where}, (k, name)
            command = meta["command"].replace("'", "")
            if not by_reproduce:
                assert (f"--teacher {teacher} --eval-seed {70_000 + 1000 * k} --episodes 16 --corruption-probs 0 "
                        "0.95 --attacks [first_order@teacher,first_order@policy_critic]") in command, (k, name)
            else:
                assert command.startswith(f"torchrl-suas reproduce preset={preset} seeds=[{k}] ")
                assert shipped["teacher"].endswith(f"seed{k}/nominal/checkpoints/final.pt")
                assert f"chosen by its stage seed{k}/select_{name}" in command


def test_the_stage_plan_of_the_preset_by_hand():
    from torchrl_suas.experiments.reproduction import stage_plan

    plan = stage_plan(parse_config(ReproduceConfig, ["preset=tuned_warm_d005_sel", "suite=strongest"]), [2])
    assert list(plan) == ["seed2/nominal", "seed2/robust", "seed2/neither", "seed2/select_robust",
                          "seed2/select_neither", "seed2/eval"]
    # 2e6 / 24,500 = 81.6 iterations, a checkpoint every 10: 9 candidates x 16 episodes x 2 R x 1000 s x
    # 0.065 ms per simulated second x 2 attacks at a quarter of the strongest suite's 25x
    assert plan["seed2/select_neither"] == pytest.approx(9 * 16 * 2 * 1000 * 0.065e-3 * 25 / 4 * 2)
    assert "seed2/select_robust" not in stage_plan(parse_config(ReproduceConfig, ["preset=tuned"]), [2])


@pytest.mark.parametrize("args, fragment", [
    (["selection.episodes=0"], "selection.episodes: must be an integer >= 1"),
    (["selection.corruption_probs=[0.5,2]"], "selection.corruption_probs: must be a non-empty list"),
    (["selection.attacks=[nope@teacher]"], "selection.attacks: must be a suite name or a list"),
    (["selection.max_delay=0"], "selection.max_delay: must be a number of seconds > 0"),
    (["selection.enabled=maybe"], "selection.enabled"),
    (["seeds=[0,3]", "selection.eval_seed=17000"], "training seed 3's validation rollouts (seeds 20000-20031)"),
])
def test_bad_selection_values_name_their_key(args, fragment):
    with pytest.raises(ConfigError, match=fragment.replace("[", r"\[").replace("(", r"\(").replace(")", r"\)")):
        parse_config(ReproduceConfig, ["preset=tuned_warm_d005_sel", *args])
