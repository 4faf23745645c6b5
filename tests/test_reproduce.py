"""`reproduce preset=quick` end to end (the CI smoke run of every recipe), and its restartability."""

import csv
import json

import pytest

from torchrl_suas.runs.config import ConfigError, parse_config
from torchrl_suas.experiments.reproduction import POLICIES
from torchrl_suas.recipes.reproduce import ReproduceConfig, run
from torchrl_suas.runs.stages import completed
from tiny import load_tool


def test_quick_reproduction_and_restart(tmp_path):
    cfg = parse_config(ReproduceConfig, ["preset=quick", f"run_dir={tmp_path}", "progress=false"])
    first = run(cfg)
    for name in ("report.md", "results.csv", "results.md", "config.yaml", "figures/fig1_airspace.png",
                 "figures/fig3_nominal_vs_robust.png", "figures/fig4_snapshot_R035.png", "figures/fig5_ablation.png"):
        assert (tmp_path / name).is_file(), name
    for policy in POLICIES:
        assert (tmp_path / "seed0" / policy / "checkpoints" / "final.pt").is_file()
    rows = list(csv.DictReader(open(tmp_path / "results.csv")))
    assert {r["policy"] for r in rows} == set(POLICIES) and len(rows) == len(POLICIES) * 3
    report = (tmp_path / "report.md").read_text()
    assert "The paper's claims and ours" in report and "seed0/robust" in report
    # the same command again: every stage is up to date and skipped, outputs unchanged
    again = run(cfg)
    assert [s["finished"] for s in again["stages"]] == [s["finished"] for s in first["stages"]]
    # a changed stage config invalidates that stage only
    record = first["stages"][0]
    assert completed(tmp_path / "seed0" / "nominal", record["spec"]) is not None
    assert completed(tmp_path / "seed0" / "nominal", {**record["spec"], "lr": 1.0}) is None
    # the ablation recipe on the same teacher, reusing the robust run as the "full" variant
    from torchrl_suas.recipes.ablate import AblateConfig
    from torchrl_suas.recipes.ablate import run as ablate

    seed0 = tmp_path / "seed0"
    out = ablate(parse_config(AblateConfig, ["preset=quick", f"run_dir={tmp_path / 'ablate'}", "progress=false",
                                             f"teacher={seed0 / 'nominal'}", f"full={seed0 / 'robust'}",
                                             "variants=[anchor_only,neither]", "workers=2"]))
    assert {s["policy"] for s in out["summary"]} == {"robust", "anchor_only", "neither"}
    assert (tmp_path / "ablate" / "fig5_ablation.png").is_file()
    # the variants trained in two parallel processes are the same stages as reproduce's serial ones
    # (up to how the teacher was named: a run folder here, its final checkpoint there)
    for variant in ("anchor_only", "neither"):
        parallel = json.loads((tmp_path / "ablate" / "seed0" / variant / "stage.json").read_text())["spec"]
        serial = json.loads((seed0 / variant / "stage.json").read_text())["spec"]
        assert {**parallel, "teacher": None} == {**serial, "teacher": None}, variant
        assert (tmp_path / "ablate" / "seed0" / variant / "checkpoints" / "final.pt").is_file()


def test_stage_plan_of_the_paper_preset_by_hand():
    from torchrl_suas.experiments.reproduction import stage_plan

    plan = stage_plan(parse_config(ReproduceConfig, ["preset=paper"]), [0, 1])
    assert list(plan)[:6] == ["seed0/nominal", "seed0/robust", "seed0/inv_only", "seed0/anchor_only",
                              "seed0/neither", "seed0/eval"] and len(plan) == 12
    assert plan["seed0/nominal"] == pytest.approx(2e6 / 12000) and plan["seed1/neither"] == pytest.approx(2e6 / 6000)
    assert plan["seed0/eval"] == pytest.approx(5 * 100 * 21 * 0.065)  # 5 policies x 21 R x 100 episodes x 0.065 s
    given = stage_plan(parse_config(ReproduceConfig, ["preset=paper"]), [0], given={"nominal": "a", "robust": "b"})
    assert list(given) == ["seed0/inv_only", "seed0/anchor_only", "seed0/neither", "seed0/eval"]


def test_robust_train_overrides_the_phase2_stages_only(tmp_path):
    """``robust_train``: the 4x robust stage with the delay term on top of the tuned preset; phase 1
    keeps the preset's budget and scenario, ``env`` is merged key by key, and the ETA follows."""
    from torchrl_suas.experiments.reproduction import phase2_common, stage_plan, train_common

    cfg = parse_config(ReproduceConfig, ["preset=tuned", "train_env.horizon=900", "robust_train.total_agent_transitions=8000000",
                                         "robust_train.env.lambda_delay=0.005"])
    one, two = train_common(cfg, 3), phase2_common(cfg, 3)
    assert (one["total_agent_transitions"], one["env"], one["entropy_coeff"]) == (2_000_000, {"horizon": 900}, 0.01)
    assert (two["total_agent_transitions"], two["env"], two["entropy_coeff"]) == (
        8_000_000, {"horizon": 900, "lambda_delay": 0.005}, 0.01)
    assert {k: v for k, v in two.items() if k not in ("total_agent_transitions", "env")} == \
        {k: v for k, v in one.items() if k not in ("total_agent_transitions", "env")}
    plan = stage_plan(cfg, [3])
    assert plan["seed3/nominal"] == pytest.approx(2e6 / 12000) and plan["seed3/neither"] == pytest.approx(8e6 / 6000)
    # what the neither stage's robust recipe is given
    from torchrl_suas.experiments.pipeline import PHASES, training_overrides
    from torchrl_suas.experiments.reproduction import phase2_jobs

    settings = phase2_jobs(cfg, {"nominal": "nominal_tuned_seed3"})["neither"]
    stage = parse_config(PHASES["robust"][0], training_overrides(tmp_path / "neither", settings, two))
    assert (stage.total_agent_transitions, stage.env["lambda_delay"], stage.env["horizon"]) == (8_000_000, 0.005, 900)
    assert (stage.lambda_inv, stage.lambda_anchor, stage.seed) == (0.0, 0.0, 3)
    assert phase2_common(parse_config(ReproduceConfig, ["preset=tuned"]), 0) == train_common(
        parse_config(ReproduceConfig, ["preset=tuned"]), 0)
    # the preset tuned_x4_d005 is this stage
    preset = parse_config(ReproduceConfig, ["preset=tuned_x4_d005", "train_env.horizon=900"])
    assert (train_common(preset, 3), phase2_common(preset, 3)) == (one, two)


def test_pipeline_progress_counts_stages_and_drops_skipped_ones(tmp_path):
    from torchrl_suas.runs.stages import PipelineProgress, run_stage

    progress = PipelineProgress({"a": 10.0, "b": 30.0}, enabled=False)
    run_stage("a", tmp_path / "a", {"x": 1}, lambda: {}, log=lambda m: None, progress=progress)
    assert progress.work_done == 10 and progress.total == 40 and progress.done_stages == 1
    progress = PipelineProgress({"a": 10.0, "b": 30.0}, enabled=False)
    run_stage("a", tmp_path / "a", {"x": 1}, lambda: {}, log=lambda m: None, progress=progress)  # skipped
    assert progress.work_done == 0 and progress.total == 30


def test_claims_section_states_agree_and_differ():
    from torchrl_suas.analysis.claims import claims_section

    def row(policy, r, nmac, sep, sem=0.1):
        return {"policy": policy, "R": r, "nmac_events_mean": nmac, "nmac_events_std": 0.0, "nmac_events_sem": sem,
                "min_separation_mean": sep}

    summary = [row("nominal", 0.0, 0.0, 200), row("robust", 0.0, 0.05, 210),
               row("nominal", 0.5, 1.0, 60), row("robust", 0.5, 0.2, 130),
               row("nominal", 0.95, 7.0, 7), row("robust", 0.95, 7.4, 16)]
    lines = claims_section(summary).splitlines()
    assert "**agree** (<= 0.2)" in lines[2]  # robust worst 0.05 for R <= 0.35
    assert "**differ** on the ordering" in lines[3]  # 7.4 > 7.0 at R = 0.95
    assert "**agree** (within one s.e. = 0.100)" in lines[4]
    assert "not at R = 0.95 | **differ**" in lines[5] and "not at R = - | **agree**" in lines[6]
    summary[1] = row("robust", 0.0, 0.0, 210, sem=0.0)
    summary[0] = row("nominal", 0.0, 0.2, 200, sem=0.05)  # robust better by more than one s.e.
    assert "**differ** (within one s.e. = 0.050; robust safer by 0.20)" in claims_section(summary).splitlines()[4]


def test_wide_table_has_one_column_per_policy():
    from torchrl_suas.analysis.tables import wide_table

    summary = [{"policy": p, "R": r, "nmac_events_mean": m, "nmac_events_std": 0.5}
               for p, r, m in [("nominal", 0.0, 0.0), ("robust", 0.0, 1.0), ("nominal", 0.5, 2.0)]]
    lines = wide_table(summary, "nmac_events").splitlines()
    assert lines[0] == "| R | nominal | robust |"
    assert lines[2] == "| 0.00 | 0.00 ± 0.50 | 1.00 ± 0.50 |" and lines[3] == "| 0.50 | 2.00 ± 0.50 |  |"


def test_reproduce_from_the_shipped_policies_trains_nothing(tmp_path):
    from torchrl_suas.pretrained import shipped_path

    cfg = parse_config(ReproduceConfig, ["preset=quick", "pretrained=true", f"run_dir={tmp_path}", "progress=false",
                                         "episodes=1", "corruption_probs=[0,1]", "variants=[neither]"])
    assert cfg.resolved("seeds") == [0]
    out = run(cfg)
    assert [s["stage"] for s in out["stages"]] == ["seed0/eval"]  # no training stage ran
    assert not (tmp_path / "seed0" / "nominal").exists()
    spec = out["stages"][0]["spec"]
    assert spec["policies"] == [str(shipped_path(p)) for p in ("nominal", "robust", "neither")]
    assert spec["teacher"] == str(shipped_path("nominal"))
    assert {r["policy"] for r in out["summary"]} == {"nominal", "robust", "neither"}
    report = (tmp_path / "report.md").read_text()
    assert "Shipped policies (trained earlier, not by this run)" in report and "| neither |" in report
    assert (tmp_path / "figures" / "fig5_ablation.png").is_file()
    with pytest.raises(Exception, match="seeds"):
        parse_config(ReproduceConfig, ["preset=paper", "pretrained=true", "seeds=[0,7]"])


def test_an_interrupted_evaluation_stage_continues_its_sweep(tmp_path, monkeypatch):
    """A killed evaluation stage keeps its finished rollouts: the same command resumes the sweep in
    place (no folder moved aside) and writes the uninterrupted stage's episodes."""
    from torchrl_suas.evaluation import sweep
    from torchrl_suas.evaluation.resume import PARTIAL_EPISODES

    cfg = parse_config(ReproduceConfig, ["preset=quick", "pretrained=true", f"run_dir={tmp_path}", "progress=false",
                                         "episodes=2", "corruption_probs=[0,1]", "variants=[neither]",
                                         "env.horizon=100"])
    run(cfg)
    folder = tmp_path / "seed0" / "eval"
    episodes = (folder / "episodes.csv").read_bytes()
    rows = json.loads((folder / "episodes.json").read_text())
    for path in folder.iterdir():  # as killed mid-sweep: its config and the rows of the rollouts that finished
        if path.is_file() and path.name != "config.yaml":
            path.unlink()
    finished = [r for r in rows if r["policy"] == "nominal" and r["action_mode"] == "greedy"]
    (folder / PARTIAL_EPISODES).write_text("".join(json.dumps(r) + "\n" for r in finished))
    calls = []
    real = sweep.evaluate_chunk
    monkeypatch.setattr(sweep, "evaluate_chunk", lambda *a, **k: calls.append(a[2]) or real(*a, **k))
    run(cfg)
    assert (folder / "episodes.csv").read_bytes() == episodes
    assert "nominal" not in calls and {"robust", "neither"} <= set(calls)  # only the unfinished rollouts ran
    assert sorted(p.name for p in folder.parent.iterdir()) == ["eval"]  # nothing moved aside


def test_an_evaluation_stage_of_another_config_is_replaced_not_resumed(tmp_path):
    """A stage folder whose unfinished sweep has another config is moved aside (``overwrite``), with
    a log line naming the difference; one of the same config is resumed; an empty one runs as is."""
    from torchrl_suas.evaluation.config import EvalConfig
    from torchrl_suas.evaluation.resume import PARTIAL_EPISODES
    from torchrl_suas.experiments.pipeline import _continue_or_replace
    from torchrl_suas.runs.config import save_resolved

    folder = tmp_path / "eval"
    overrides = [f"run_dir={folder}", "policies=[no_control]", "corruption_probs=[0]", "episodes=2"]
    cfg = parse_config(EvalConfig, overrides)
    assert _continue_or_replace(folder, overrides, cfg, print) is cfg
    save_resolved(parse_config(EvalConfig, overrides[:-1] + ["episodes=1"]), folder)
    (folder / PARTIAL_EPISODES).write_text("")
    logs = []
    replaced = _continue_or_replace(folder, overrides, cfg, logs.append)
    assert replaced.overwrite and not replaced.resume
    assert len(logs) == 1 and "moving it aside" in logs[0] and "episodes: recorded 1, this run has 2" in logs[0]
    save_resolved(cfg, folder)
    resumed = _continue_or_replace(folder, overrides, cfg, logs.append)
    assert resumed.resume == str(folder) and not resumed.overwrite and len(logs) == 1


def test_reproduce_from_the_shipped_policies_of_two_seeds(tmp_path):
    from torchrl_suas.experiments.reproduction import shipped_seeds

    assert shipped_seeds() == [0, 1, 2, 3, 4]  # the paper preset's seeds with all five policies shipped
    assert shipped_seeds("tuned") == list(range(10))  # seeds 5-9: docs/results/tuned-seeds5-9
    assert shipped_seeds("tuned_x4_d005") == [0, 1, 2, 3, 4]
    cfg = parse_config(ReproduceConfig, ["preset=quick", "pretrained=true", "seeds=[0,1]", f"run_dir={tmp_path}",
                                         "progress=false", "episodes=1", "corruption_probs=[0]", "variants=[]"])
    out = run(cfg)
    assert [s["stage"] for s in out["stages"]] == ["seed0/eval", "seed1/eval"]
    assert out["stages"][1]["spec"]["policies"][1].endswith("robust_seed1.pt")
    assert {s["seeds"] for s in out["summary"]} == {2}  # mean ± std across the two seeds
    assert "| robust_seed1 |" in (tmp_path / "report.md").read_text()


def test_results_of_several_runs_combine_across_seeds(tmp_path, capsys):
    from torchrl_suas.analysis.tables import read_results_csv, write_results_csv
    from torchrl_suas.experiments.report import main

    def row(nmac, sep):
        stats = {f"{m}_{s}": 0.0 for m in ("nmac_time", "los_events", "completed_flights", "mean_delay")
                 for s in ("mean", "std", "sem")}
        return {"policy": "robust", "R": 0.5, "episodes": 100, "seeds": 1, "nmac_events_mean": nmac,
                "nmac_events_std": 1.0, "nmac_events_sem": 0.1, "min_separation_mean": sep,
                "min_separation_std": 9.0, "min_separation_sem": 0.9, **stats}

    write_results_csv([row(1.0, 100.0)], tmp_path / "a.csv")
    write_results_csv([row(3.0, 140.0)], tmp_path / "b.csv")
    assert read_results_csv(tmp_path / "a.csv")[0]["nmac_events_mean"] == 1.0
    main([str(tmp_path / "a.csv"), str(tmp_path / "b.csv")])
    out = capsys.readouterr().out
    assert "across 2 runs" in out and "| 0.50 | 2.00 ± " in out and "| 0.50 | 120 ± " in out


def test_reproduce_strongest_suite_across_shipped_seeds(tmp_path, capsys):
    """suite=strongest: every seed's sweep under the whole suite, greedy and sampled; one report
    across the training seeds with bootstrap CIs and P(improvement)."""
    import csv

    cfg = parse_config(ReproduceConfig, ["preset=quick", "pretrained=true", "seeds=[0,1]", f"run_dir={tmp_path}",
                                         "progress=false", "episodes=2", "corruption_probs=[0,1]", "variants=[]",
                                         "suite=strongest", "env.horizon=30", "workers=2"])
    run(cfg)
    cells = list(csv.DictReader(open(tmp_path / "results_all.csv")))
    strongest = [c for c in cells if c["attack"] == "strongest"]
    assert {(c["policy"], c["action_mode"]) for c in strongest} == {
        (p, m) for p in ("nominal", "robust") for m in ("greedy", "sampled")}
    assert all(c["seeds"] == "2" and c["episodes"] == "4" for c in strongest)
    table = list(csv.DictReader(open(tmp_path / "strongest.csv")))
    assert {r["train_seed"] for r in table} == {"0", "1"}
    report = (tmp_path / "report.md").read_text()
    assert "Robustness across training seeds [0, 1]" in report
    assert "P(robust has fewer NMAC events than the reference)" in report and "| strongest | sampled |" in report
    assert "| robust | 1 | `robust_seed1` |" in report  # the entropy of each evaluated checkpoint
    assert (tmp_path / "figures" / "fig_strongest.png").is_file() and "fig_strongest.png" in report
    with pytest.raises(Exception, match="suite"):
        parse_config(ReproduceConfig, ["suite=banana"])
    # tools/repool.py rebuilds the pooled tables and the report's robustness section from the kept sweeps
    written = {name: (tmp_path / name).read_text() for name in ("results_all.csv", "strongest.csv", "report.md")}
    heading = "## Robustness across training seeds [0, 1] (95% nested bootstrap CIs)\n\n"
    assert heading in written["report.md"]
    for name in ("results_all.csv", "strongest.csv"):
        (tmp_path / name).write_text("stale\n")
    (tmp_path / "report.md").write_text(report.replace("| strongest | sampled |", "| stale | sampled |"))
    repool = load_tool("repool")
    assert repool.main([str(tmp_path)]) == 0
    written["report.md"] = written["report.md"].replace(heading, heading + repool.RECOMPUTED)
    assert {name: (tmp_path / name).read_text() for name in written} == written
    (tmp_path / "seed1" / "eval" / "summary.csv").unlink()
    assert repool.main([str(tmp_path)]) == 2
    assert "seed1/eval/summary.csv: not found" in capsys.readouterr().err
    (tmp_path / "config.yaml").write_text("pretrained: [")
    with pytest.raises(ConfigError, match="config.yaml: not YAML"):
        repool.repool(tmp_path)


def test_stage_fingerprints_consumed_checkpoints_by_content(tmp_path):
    from torchrl_suas.runs.stages import completed, run_stage

    a = tmp_path / "a"
    (a / "teacher").mkdir(parents=True)
    (a / "teacher" / "final.pt").write_bytes(b"weights-1")
    spec = {"recipe": "robust", "teacher": str(a / "teacher" / "final.pt"), "lr": 1e-3}
    logs = []
    run_stage("s", a / "stage", spec, lambda: {"ok": 1}, log=logs.append)
    # the whole folder moves: the same teacher content under another path is the same stage
    b = tmp_path / "b"
    a.rename(b)
    moved = {**spec, "teacher": str(b / "teacher" / "final.pt")}
    assert completed(b / "stage", moved) is not None
    assert run_stage("s", b / "stage", moved, lambda: {"ok": 2}, log=logs.append)["result"] == {"ok": 1}
    # other teacher weights at the same path, or another value: run again, naming every differing key
    (b / "teacher" / "final.pt").write_bytes(b"weights-2")
    assert completed(b / "stage", moved) is None
    logs.clear()
    assert run_stage("s", b / "stage", {**moved, "lr": 1e-4}, lambda: {"ok": 3}, log=logs.append)["result"] == {"ok": 3}
    assert "recorded config differs" in logs[0] and "teacher: recorded 'sha256:" in logs[0] and "lr: recorded 0.001" in logs[0]
    # a record whose outputs do not match (verify gives a reason) is run again
    logs.clear()
    out = run_stage("s", b / "stage", {**moved, "lr": 1e-4}, lambda: {"ok": 4}, log=logs.append,
                    verify=lambda record: "final.pt is missing")
    assert out["result"] == {"ok": 4} and "final.pt is missing" in logs[0]


def test_the_tuned_preset_beside_the_paper_preset():
    from torchrl_suas.experiments.reproduction import PRESETS, _shipped_name, preset_policies
    from torchrl_suas.training import TrainConfig

    paper = parse_config(ReproduceConfig, ["preset=paper"])
    assert PRESETS["paper"]["train"] == {} and TrainConfig.entropy_coeff == 0.1  # the paper's values
    assert paper.resolved("variants") == ["inv_only", "anchor_only", "neither"]
    tuned = parse_config(ReproduceConfig, ["preset=tuned"])
    assert tuned.resolved("seeds") == [0, 1, 2, 3, 4] and tuned.resolved("variants") == ["neither"]
    assert preset_policies("tuned") == ("nominal", "robust", "neither")
    assert [_shipped_name("robust", k, "tuned") for k in (0, 3)] == ["robust_tuned", "robust_tuned_seed3"]
    assert parse_config(ReproduceConfig, ["preset=tuned", "variants=[]"]).resolved("variants") == []
    # tuned_x4_d005: the tuned preset but for its phase-2 stages, and the tuned teachers
    x4 = {k: v for k, v in PRESETS["tuned_x4_d005"].items() if k not in ("robust_train", "shipped")}
    assert x4 == {k: v for k, v in PRESETS["tuned"].items() if k != "shipped"}
    assert [_shipped_name(p, 3, "tuned_x4_d005") for p in preset_policies("tuned_x4_d005")] == [
        "nominal_tuned_seed3", "robust_x4_d005_tuned_seed3", "neither_x4_d005_tuned_seed3"]
