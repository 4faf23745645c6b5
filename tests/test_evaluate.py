"""Evaluation recipe and CLI: output files, batching over R, config errors before work."""

import csv
import json
import math
import re
from pathlib import Path

import pytest
import yaml

from torchrl_suas.cli import main
from torchrl_suas.runs.config import ConfigError, parse_config
from torchrl_suas.analysis.tables import summarise
from torchrl_suas.recipes.evaluate import EvalConfig, run
from tiny import load_tool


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


# ----------------------------------------------------------------------------- the attack suite
from torchrl_suas.evaluation.suite import SUITES, parse_suite  # noqa: E402


def test_suite_parsing():
    assert [s.label for s in parse_suite("strongest")] == list(SUITES["strongest"]) == [
        "first_order@teacher", "first_order@policy_critic", "pgd@policy_critic", "policy_kl@policy_actor"]
    assert [s.label for s in parse_suite(["uniform", "pgd@teacher"])] == ["uniform", "pgd@teacher"]
    assert parse_config(EvalConfig, []).attacks == ["first_order@teacher"]  # the paper's protocol
    assert parse_config(EvalConfig, ["attack=policy_kl"]).attacks == ["policy_kl@policy_actor"]
    assert parse_config(EvalConfig, ["attack=pgd", "attack_target=policy_critic"]).attacks == ["pgd@policy_critic"]
    assert parse_config(EvalConfig, ["attacks=strongest"]).attacks == list(SUITES["strongest"])
    assert parse_config(EvalConfig, ["greedy=false"]).action_modes == ["sampled"]


@pytest.mark.parametrize("override, message", [
    ("attacks=banana", "unknown suite 'banana'"),
    ("attacks=[banana@teacher]", "unknown attack 'banana'"),
    ("attacks=[first_order@nobody]", "first_order needs a target, one of"),
    ("attacks=[uniform@teacher]", "differentiates no network"),
    ("attacks=[pgd@teacher,pgd@teacher]", "appears twice"),
    ("attack=banana", "unknown attack 'banana'"),
    ("action_modes=[greedy,banana]", "action_modes"),
    ("action_modes=[greedy,greedy]", "action_modes"),
    ("policies=[robust,robust]", "distinct \\(label, training seed\\)"),
    ("labels=[a,a]", "distinct \\(label, training seed\\)"),
    ("corruption_probs=[abc]", "corruption_probs"),
    ("corruption_probs=[0.5,0.5]", "corruption_probs"),
])
def test_suite_refusals(override, message, tmp_path, capsys):
    with pytest.raises(ConfigError, match=message):
        parse_config(EvalConfig, [override, "attack_target=teacher"] if override.startswith("attack=") else [override])
    assert main(["evaluate", override, f"run_dir={tmp_path / 'run'}"]) == 2
    assert not (tmp_path / "run").exists()


def test_attacks_and_legacy_keys_are_exclusive():
    with pytest.raises(ConfigError, match="attacks"):
        parse_config(EvalConfig, ["attacks=strongest", "attack=pgd"])


def test_strongest_suite_outputs(tmp_path):
    """Every (policy, R, mode, attack) cell in episodes.csv; strongest.csv names the attack with the
    most NMAC events per episode; baselines stand for every cell with one rollout."""
    args = [f"run_dir={tmp_path}", "episodes=2", "env.horizon=60", "progress=false", "plot=false",
            "policies=[nominal,no_control]", "attacks=strongest", "action_modes=[greedy,sampled]",
            "corruption_probs=[0.0,1.0]", "bootstrap_reps=200", "workers=1"]
    out = run(parse_config(EvalConfig, args))
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    assert list(rows[0])[:11] == ["policy", "train_seed", "R", "action_mode", "attack", "episode", "nmac_events",
                                  "min_separation", "nmac_time", "completed_flights", "mean_delay"]
    assert len(rows) == 2 * 2 * 2 * 4 * 2 and {r["train_seed"] for r in rows} == {"0", ""}
    table = list(csv.DictReader(open(tmp_path / "strongest.csv")))
    assert list(table[0]) == ["policy", "train_seed", "R", "action_mode", "strongest_attack", "nmac_events",
                              "min_separation", "mean_delay", "completed_flights", "episodes"]
    for t in table:
        cell = [r for r in rows if (r["policy"], r["R"], r["action_mode"]) == (t["policy"], t["R"], t["action_mode"])]
        means = {a: sum(float(r["nmac_events"]) for r in cell if r["attack"] == a) / 2 for a in SUITES["strongest"]}
        if float(t["R"]) > 0:
            assert float(t["nmac_events"]) == max(means.values()) == means[t["strongest_attack"]]
        else:
            assert t["strongest_attack"] == "first_order@teacher"
    no_control = [r for r in rows if r["policy"] == "no_control"]
    assert len({(r["episode"], r["R"], r["nmac_events"], r["min_separation"]) for r in no_control}) == 4
    summary = {(s["policy"], s["R"], s["action_mode"], s["attack"]): s for s in out["summary"]}
    assert all(s["completed_flights_mean"] == 0 for s in out["summary"])  # a 60 s horizon completes no flight
    assert all(math.isnan(s["completed_fraction"]) for s in out["summary"])  # 0 / 0: undefined, not 0 or 1
    assert summary[("nominal", 1.0, "sampled", "strongest")]["nmac_events_ci_lo"] >= 0.0
    improvement = list(csv.DictReader(open(tmp_path / "improvement.csv")))
    assert {(r["policy"], r["reference"]) for r in improvement} == {("no_control", "nominal")}
    assert all(0.0 <= float(r["p_lo"]) <= float(r["p"]) <= float(r["p_hi"]) <= 1.0 for r in improvement)


def test_completed_fraction_is_against_no_control_on_the_same_episodes():
    from torchrl_suas.evaluation.sweep import add_completed_fraction as _efficiency

    summary = [{"policy": "no_control", "R": 0.5, "completed_flights_mean": 20.0},
               {"policy": "robust", "R": 0.5, "completed_flights_mean": 15.0}]
    _efficiency(parse_config(EvalConfig, []), summary)
    assert [s["completed_fraction"] for s in summary] == [1.0, 0.75]


def test_sampled_actions_are_reproducible_by_seed(tmp_path):
    """Same eval_seed, same sampled flights, whatever the process layout; another eval_seed or the
    greedy mode gives other flights."""
    args = ["episodes=2", "env.horizon=80", "progress=false", "plot=false", "policies=[robust]",
            "action_modes=[sampled]", "corruption_probs=[0.0,0.5]", "bootstrap_reps=100", "max_batch=2"]

    def episodes(*extra):
        out = run(parse_config(EvalConfig, args + [f"run_dir={tmp_path / str(len(list(tmp_path.iterdir())))}", *extra]))
        return [(r["R"], r["episode"], r["min_separation"], r["nmac_events"])
                for r in csv.DictReader(open(Path(out["run_dir"]) / "episodes.csv"))]

    serial = episodes("workers=1")
    assert episodes("workers=1") == serial == episodes("workers=2")
    assert episodes("workers=1", "eval_seed=7") != serial
    assert episodes("workers=1", "action_modes=[greedy]") != serial


def test_progress_moves_during_a_rollout():
    from torchrl_suas.evaluation.sweep import PROGRESS_STEPS, evaluate_chunk

    cfg = parse_config(EvalConfig, ["policy=nominal", "env.horizon=50", "corruption_probs=[0]", "episodes=3"])
    calls = []
    evaluate_chunk(cfg, "nominal", "nominal", 0, "greedy", cfg.attacks[0], 0, [(0.0, e) for e in range(3)], "cpu",
                   on_steps=calls.append)
    assert len(calls) == math.ceil(50 / PROGRESS_STEPS) and sum(calls) == 3 * 50


def _clean_sigint():
    """In the child: SIGINT unblocked and at its default, as a shell starts a command (the signal mask
    and ignored signals are inherited, and other tests' libraries may have changed the test process's)."""
    import signal

    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_sigint_keeps_the_finished_rollouts(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    run_dir = tmp_path / "ev"
    proc = subprocess.Popen([sys.executable, "-m", "torchrl_suas.cli", "evaluate", f"run_dir={run_dir}",
                             "policies=[nominal,no_control]", "corruption_probs=[0,0.5,1]", "episodes=4",
                             "max_batch=1", "env.horizon=150", "workers=2", "threads=1", "plot=false", "progress=false"],
                            stderr=subprocess.PIPE, text=True, preexec_fn=_clean_sigint)
    partial = run_dir / "episodes.partial.jsonl"
    deadline = time.time() + 240
    while time.time() < deadline and not (partial.is_file() and partial.read_text().count("\n") >= 2):
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted; kept the" in err and "of 24 rollouts" in err
    rows = list(csv.DictReader(open(run_dir / "episodes.csv")))
    assert 2 <= len(rows) < 24  # the finished rollouts (one episode each), not the whole sweep
    assert f"resume={run_dir}" in err and partial.exists()  # kept for resume (tested below)


def test_resume_runs_only_the_missing_rollouts_and_writes_the_uninterrupted_outputs(tmp_path, monkeypatch):
    """A killed sweep leaves its finished rollouts in episodes.partial.jsonl, perhaps a rollout cut
    while written and a torn last line; ``resume=`` runs the other rollouts only, and every output
    file is byte for byte the uninterrupted sweep's."""
    import shutil

    from torchrl_suas.evaluation import sweep
    from torchrl_suas.evaluation.resume import PARTIAL_EPISODES, in_task_order

    args = ["policies=[nominal,no_control]", "corruption_probs=[0.0,1.0]", "episodes=3", "max_batch=2",
            "env.horizon=60", "action_modes=[greedy,sampled]", "workers=1", "plot=false", "progress=false",
            "bootstrap_reps=100"]
    ref = tmp_path / "ref"
    cfg = parse_config(EvalConfig, args + [f"run_dir={ref}"])
    run(cfg)
    tasks = sweep.sweep_tasks(cfg)
    assert len(tasks) == 3 * 2 + 3  # nominal: 3 chunks x 2 modes; no_control: 3 chunks once
    rows = json.loads((ref / "episodes.json").read_text())
    done, _ = in_task_order(cfg, tasks, rows)
    assert sorted(done) == list(range(len(tasks)))
    kept = [done[1], done[4], done[6]]  # as finished by workers, out of order
    lines = [json.dumps(r) + "\n" for rows_ in kept for r in rows_] + [json.dumps(done[2][0]) + "\n"]
    calls = []
    real = sweep.evaluate_chunk
    monkeypatch.setattr(sweep, "evaluate_chunk", lambda *a, **k: calls.append(a[5]) or real(*a, **k))
    cut = tmp_path / "cut"
    for workers in (1, 2):  # the process layout may change
        shutil.rmtree(cut, ignore_errors=True)
        cut.mkdir()
        shutil.copy(ref / "config.yaml", cut / "config.yaml")
        (cut / PARTIAL_EPISODES).write_text("".join(lines) + json.dumps(done[3][0])[:25])  # + a torn last line
        with pytest.raises(ConfigError, match="resume: this sweep differs from .*episodes: recorded 3, this run has 4"):
            parse_config(EvalConfig, args + ["episodes=4", f"resume={cut}"])
        run(parse_config(EvalConfig, args + [f"resume={cut}", f"workers={workers}"]))
        for name in ("episodes.csv", "episodes.json", "strongest.csv", "summary.csv", "summary.md", "improvement.csv"):
            if (ref / name).exists():
                assert (cut / name).read_bytes() == (ref / name).read_bytes(), (workers, name)
        assert not (cut / PARTIAL_EPISODES).exists()
    assert len(calls) == len(tasks) - 3  # serially: the three finished rollouts were not run again
    with pytest.raises(ConfigError, match="holds a finished sweep"):
        parse_config(EvalConfig, args + [f"resume={cut}"])


def test_headline_power_table_by_hand(tmp_path):
    """``headline.py --power``: the per-seed means 2, 4 and 6 of one (policy, mode) at R = 0.95 have SD 2;
    a difference of 1 then needs 63 seeds per procedure (tests/test_stats.py pins that number)."""
    for seed, nmac in enumerate([2.0, 4.0, 6.0]):
        folder = tmp_path / f"seed{seed}" / "eval"
        folder.mkdir(parents=True)
        (folder / "strongest.csv").write_text("policy,train_seed,R,action_mode,strongest_attack,nmac_events\n"
                                              f"robust,{seed},0.95,greedy,first_order@teacher,{nmac}\n"
                                              f"robust,{seed},0.0,greedy,first_order@teacher,0.0\n")
    headline = load_tool("headline")
    table = headline.power_table(headline.seed_means([tmp_path]), delta=1.0)
    assert table.splitlines()[2:] == ["| robust, greedy | 3 | 4.00 | 2.00 | 63 |"]


def test_headline_paired_power_table_by_hand(tmp_path):
    """``headline.py --power`` seed by seed: robust 2, 4, 6 against neither 3, 4, 7 at R = 0.95 differ by
    -1, 0, -1 (mean -0.67, SD 0.577); the paired test needs 2.80158^2 * 0.577^2 = 2.62 -> 3 pairs; the
    correlation is 8 / sqrt(8 * 8.667) = 0.96; unpaired, the pooled SD sqrt((4 + 4.333) / 2) = 2.04 needs
    2 * 2.80158^2 * 4.1667 = 65.4 -> 66 seeds per procedure. Seed 3, where neither was not evaluated, is
    left out."""
    rows = {0: (2.0, 3.0), 1: (4.0, 4.0), 2: (6.0, 7.0), 3: (100.0, None)}
    for seed, (robust, neither) in rows.items():
        folder = tmp_path / f"seed{seed}" / "eval"
        folder.mkdir(parents=True)
        text = "policy,train_seed,R,action_mode,strongest_attack,nmac_events\n"
        text += f"robust,{seed},0.95,greedy,first_order@teacher,{robust}\n"
        text += "" if neither is None else f"neither,{seed},0.95,greedy,first_order@teacher,{neither}\n"
        (folder / "strongest.csv").write_text(text)
    headline = load_tool("headline")
    table = headline.paired_power_table(headline.seed_means([tmp_path]), "robust", ["robust", "neither"], delta=1.0)
    assert table.splitlines()[2:] == ["| robust - neither, greedy | 3 | -0.67 | 0.58 | 0.96 | 3 | 66 |"]


def _strongest_sweeps(root, values: dict, sweep: str = "eval") -> None:
    """``root/<name>/seed<k>/<sweep>/{config.yaml,strongest.csv}`` for training seeds 0 and 1:
    ``values[name][policy]`` holds the two seeds' NMAC events at R = 0.95, greedy."""
    for name, policies in values.items():
        for seed in (0, 1):
            folder = root / name / f"seed{seed}" / sweep
            folder.mkdir(parents=True)
            (folder / "config.yaml").write_text(f"eval_seed: {20000 + 1000 * seed}\nepisodes: 100\n")
            rows = "".join(f"{p},{seed},0.95,greedy,first_order@teacher,{v[seed]}\n" for p, v in policies.items())
            (folder / "strongest.csv").write_text("policy,train_seed,R,action_mode,strongest_attack,nmac_events\n" + rows)


def test_pooled_pairs_by_hand(tmp_path, capsys):
    """``tools/pooled_pairs.py``: pair (a, b) has per-seed means 1, 3 against 2, 5 (differences -1, -2),
    pair (c, d) 4, 4 against 4, 6 (0, -2): per-pair means -1.50 and -1.00, pooled -1.25 with 3 of 4
    cells lower, treated 3.00 and control 4.25; every replicate lies between the extreme cells. A
    pair whose seeds differ, or whose sweeps met other traffic, is refused with exit 2."""
    _strongest_sweeps(tmp_path, {"A": {"a": (1.0, 3.0), "b": (2.0, 5.0)}, "B": {"c": (4.0, 4.0), "d": (4.0, 6.0)}})
    tool = load_tool("pooled_pairs")
    a, b = tmp_path / "A", tmp_path / "B"
    pairs = ["--pair", f"a={a}", f"b={a}", "--pair", f"c={b}", f"d={b}"]
    tool.main(pairs)
    row = capsys.readouterr().out.splitlines()[-1]
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[:6] == ["0.95", "greedy", "-1.50", "-1.00", "3.00", "4.25"] and cells[8] == "0.75"
    assert cells[7] == "0.250"  # d = (-1, -2, 0, -2): 4 of the 16 sign patterns reach |mean| >= 1.25
    mean, lo, hi = (float(v) for v in cells[6].replace("[", "").replace("]", "").replace(",", "").split())
    assert mean == -1.25 and -2.0 <= lo <= mean <= hi <= 0.0
    tool.main(pairs + ["--leave-one-out", "0.95"])  # each pair left out: the other one's mean
    left = capsys.readouterr().out.splitlines()[-2:]
    assert left[0].startswith("| a - b | -1.00 [") and left[1].startswith("| c - d | -1.50 [")
    with pytest.raises(SystemExit) as exit_:
        tool.main(pairs + ["--leave-one-out", "0.5"])
    assert exit_.value.code == 2 and "--leave-one-out: no cells at R = 0.5" in capsys.readouterr().err
    (tmp_path / "B" / "seed1" / "eval" / "strongest.csv").write_text(
        "policy,train_seed,R,action_mode,strongest_attack,nmac_events\nc,1,0.95,greedy,first_order@teacher,4.0\n")
    with pytest.raises(SystemExit) as exit_:
        tool.main(pairs)
    assert exit_.value.code == 2 and "the cells differ" in capsys.readouterr().err
    for seed in (0, 1):  # b's sweeps again, seed 1 on other traffic
        folder = tmp_path / "C" / f"seed{seed}" / "eval"
        folder.mkdir(parents=True)
        (folder / "config.yaml").write_text(f"eval_seed: {99 if seed else 20000}\nepisodes: 100\n")
        (folder / "strongest.csv").write_text((tmp_path / "A" / f"seed{seed}" / "eval" / "strongest.csv").read_text())
    with pytest.raises(SystemExit) as exit_:
        tool.main(["--pair", f"a={tmp_path / 'A'}", f"b={tmp_path / 'C'}"])
    assert exit_.value.code == 2 and "eval_seed = 99" in capsys.readouterr().err


def test_pooled_pairs_interaction_by_hand(tmp_path, capsys):
    """``tools/pooled_pairs.py --interaction``: the pairs of ``test_pooled_pairs_by_hand`` differ by
    (-1, -2) and (0, -2) on seeds 0 and 1, so seed by seed the interaction is (-1, 0): mean -0.50, the
    first pair's difference -1.50 and the second's -1.00, one seed of two lower; every sign pattern of
    (-1, 0) reaches |mean| 0.5, so p = 1; every replicate lies between -1 and 0. Not two pairs: exit 2."""
    _strongest_sweeps(tmp_path, {"A": {"a": (1.0, 3.0), "b": (2.0, 5.0)}, "B": {"c": (4.0, 4.0), "d": (4.0, 6.0)}})
    tool = load_tool("pooled_pairs")
    a, b = tmp_path / "A", tmp_path / "B"
    tool.main(["--interaction", "--pair", f"a={a}", f"b={a}", "--pair", f"c={b}", f"d={b}"])
    out = capsys.readouterr().out.splitlines()
    assert "Interaction, seed by seed: (a - b) - (c - d); 95% bootstrap over seeds" in out
    cells = [c.strip() for c in out[-1].strip("|").split("|")]
    assert cells[:4] == ["0.95", "greedy", "-1.50", "-1.00"] and cells[5:] == ["1.000", "0.50"]
    mean, lo, hi = (float(v) for v in cells[4].replace("[", "").replace("]", "").replace(",", "").split())
    assert mean == -0.5 and -1.0 <= lo <= mean <= hi <= 0.0
    with pytest.raises(SystemExit) as exit_:
        tool.main(["--interaction", "--pair", f"a={a}", f"b={a}"])
    assert exit_.value.code == 2 and "--interaction: needs exactly two --pair, got 1" in capsys.readouterr().err


RESULTS = Path(__file__).parents[1] / "docs" / "results"


def test_kl_pooled_outputs_are_pooled_pairs_tables():
    """Every committed ``docs/results/kl-pooled/*.md`` is a ``tools/pooled_pairs.py`` output: its first line
    names the pairs and seeds pooled, and a table follows (a file overwritten by something else fails)."""
    outputs = sorted((RESULTS / "kl-pooled").glob("*.md"))
    assert outputs
    for path in outputs:
        lines = path.read_text().splitlines()
        assert re.match(r"\d+ pairs? x \d+ training seeds", lines[0]), path.name
        assert any(line.startswith(("| R | mode |", "| checkpoint | R | mode |")) for line in lines), path.name


def test_selected_pairs_pooled_table_is_its_command(capsys):
    """``docs/results/kl-pooled/selected-with-x2.md`` is what its command in ``kl-pooled/commands.sh`` prints
    from the committed sweeps, line for line (the bootstrap and the sign flips are seeded)."""
    pairs = [("warm_d005_sel", "robust-warm-d005-sel-strongest-100", "neither_warm_d005_sel",
              "neither-warm-d005-sel-strongest-100"),
             ("warm_d005_pc_sel", "robust-warm-d005-pc-sel-strongest-100", "neither_warm_d005_pc_sel",
              "neither-warm-d005-pc-sel-strongest-100"),
             ("warm_d005_mix_compact_sel", "robust-warm-d005-mix-compact-sel-strongest-100",
              "neither_warm_d005_mix_compact_sel", "neither-warm-d005-mix-compact-sel-strongest-100"),
             ("warm_d005_k15_sel", "warm-d005-k15-sel-strongest-100", "neither_warm_d005_k15_sel",
              "neither-warm-d005-k15-sel-strongest-100"),
             ("warm_d005_x2_sel", "warm-d005-x2-sel-seeds0-4", "neither_warm_d005_x2_sel",
              "neither-warm-d005-x2-sel-seeds0-4")]
    argv = [arg for a, fa, b, fb in pairs for arg in ("--pair", f"{a}={RESULTS / fa}", f"{b}={RESULTS / fb}")]
    load_tool("pooled_pairs").main(argv + ["--leave-one-out", "0.95"])
    printed = capsys.readouterr().out.rstrip("\n").splitlines()
    assert printed == (RESULTS / "kl-pooled" / "selected-with-x2.md").read_text().rstrip("\n").splitlines()


def test_pooled_pairs_folder_label_by_hand(tmp_path, capsys):
    """``tools/pooled_pairs.py`` with ``FOLDER@ITS_LABEL``: a (1, 3) against B's d (4, 6), named b in the
    tables: differences -3, -3, pooled -3.00, treated 2.00, control 5.00, both cells lower. An empty
    label after ``@``, or one with ``--checkpoints``, is refused with exit 2."""
    _strongest_sweeps(tmp_path, {"A": {"a": (1.0, 3.0)}, "B": {"c": (4.0, 4.0), "d": (4.0, 6.0)}})
    tool = load_tool("pooled_pairs")
    a, b = tmp_path / "A", tmp_path / "B"
    tool.main(["--pair", f"a={a}", f"b={b}@d"])
    out = capsys.readouterr().out.splitlines()
    assert "| R | mode | a - b |" in out[2]
    cells = [c.strip() for c in out[-1].strip("|").split("|")]
    assert cells[:5] == ["0.95", "greedy", "-3.00", "2.00", "5.00"] and cells[-1] == "1.00"
    for bad, extra in ((f"b={b}@", []), (f"b={b}@d", ["--checkpoints", "final"])):
        with pytest.raises(SystemExit) as exit_:
            tool.main(["--pair", f"a={a}", bad, *extra])
        assert exit_.value.code == 2 and capsys.readouterr().err.startswith("pooled_pairs.py: --pair")


def test_pooled_pairs_checkpoints_by_hand(tmp_path, capsys):
    """``tools/pooled_pairs.py --checkpoints``: one pair of ``select_checkpoint.py`` sweeps, two seeds, the
    treated run's checkpoints 10 and 25 (its last) with 1, 2 and 3, 5 NMAC events (seeds 0, 1) against
    the control's 10 and 30 with 2, 4 and 2, 2. At iteration 10 the differences are -1, -2 (pooled -1.50,
    treated 1.50, control 3.00, both cells lower); at ``final`` (25 against 30) +1, +3 (+2.00, treated
    4.00, control 2.00, none lower), each with p = 0.5 (2 of the 4 sign patterns reach the mean). An
    iteration a sweep lacks is refused with exit 2, naming the file, and so is ``--figure`` without
    ``--checkpoints``."""
    _strongest_sweeps(tmp_path, {"T": {"it10": (1.0, 2.0), "it25": (3.0, 5.0)},
                                 "C": {"it10": (2.0, 4.0), "it30": (2.0, 2.0)}}, sweep="validation")
    tool = load_tool("pooled_pairs")
    pair = ["--pair", f"t={tmp_path / 'T'}", f"c={tmp_path / 'C'}"]
    tool.main(pair + ["--checkpoints", "10", "final"])
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in capsys.readouterr().out.splitlines()[-2:]]
    assert [r[:3] + r[4:6] + r[7:] for r in rows] == [["10", "0.95", "greedy", "1.50", "3.00", "0.500", "1.00"],
                                                      ["final", "0.95", "greedy", "4.00", "2.00", "0.500", "0.00"]]
    assert rows[0][6].startswith("-1.50 [") and rows[1][6].startswith("+2.00 [")
    with pytest.raises(SystemExit) as exit_:
        tool.main(pair + ["--checkpoints", "25"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "has no checkpoint at iteration 25" in err and "C/seed0/validation" in err
    with pytest.raises(SystemExit) as exit_:
        tool.main(pair + ["--checkpoints", "last"])
    assert exit_.value.code == 2 and "'last' is not an iteration" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        tool.main(pair + ["--checkpoints", "10", "--sweep", "eval"])
    assert exit_.value.code == 2 and "no seed<k>/eval/strongest.csv" in capsys.readouterr().err
    (tmp_path / "T" / "seed0" / "eval").mkdir()  # a test sweep: its policy labels are not checkpoints
    (tmp_path / "T" / "seed0" / "eval" / "strongest.csv").write_text(
        "policy,train_seed,R,action_mode,strongest_attack,nmac_events\nt,0,0.95,greedy,first_order@teacher,1.0\n")
    with pytest.raises(SystemExit) as exit_:
        tool.main(pair + ["--checkpoints", "10", "--sweep", "eval"])
    assert exit_.value.code == 2 and "'t' is not a candidate label" in capsys.readouterr().err
    tool.main(pair + ["--checkpoints", "10", "final", "--figure", str(tmp_path / "fig.png")])
    assert (tmp_path / "fig.png").stat().st_size > 0
    with pytest.raises(SystemExit) as exit_:
        tool.main(pair + ["--figure", str(tmp_path / "other.png")])
    assert exit_.value.code == 2 and "--figure: needs --checkpoints" in capsys.readouterr().err


def _hand_sweeps(root, nmac: dict, episodes: int = 4, hours: dict | None = None) -> None:
    """``root/seed<k>/eval/{config.yaml,episodes.csv,summary.csv}`` for training seeds 0 and 1, one attack:
    ``nmac[policy][R]`` NMAC events in every episode and mode, 10 s of delay, 20 completed flights, and
    0.95 of no control's flights; with ``hours``, ``hours[policy]`` flight hours in every episode."""
    header = "policy,train_seed,R,action_mode,attack,episode,nmac_events,min_separation,nmac_time,completed_flights," \
             "mean_delay,los_events,mean_flight_time,spawned,deferrals" + (",flight_hours\n" if hours else "\n")
    for seed in (0, 1):
        folder = root / f"seed{seed}" / "eval"
        folder.mkdir(parents=True)
        (folder / "config.yaml").write_text(f"eval_seed: {20000 + 1000 * seed}\nepisodes: {episodes}\n")
        rows, summary = header, "policy,R,action_mode,attack,completed_fraction\n"
        for policy, by_r in nmac.items():
            for r, n in by_r.items():
                for mode in ("greedy", "sampled"):
                    extra = f",{hours[policy]}" if hours else ""
                    rows += "".join(f"{policy},{seed},{r},{mode},first_order@teacher,{e},{n},100,0,20,10,0,400,22,0{extra}\n"
                                    for e in range(episodes))
                    summary += "".join(f"{policy},{r},{mode},{a},0.95\n" for a in ("first_order@teacher", "strongest"))
        (folder / "episodes.csv").write_text(rows)
        (folder / "summary.csv").write_text(summary)


def test_attack_table_by_hand(tmp_path, capsys):
    """``tools/attack_table.py``: at R = 0.95 greedy, first_order@teacher has 3 and 2 NMAC events per episode on
    seeds 0 and 1, random_sign 1 and 4: each mean 2.50 and each the strongest in one seed; random_sign, outside
    the suite given, beats it in seed 1 by 2; first_order - random_sign is +2 and -2 seed by seed (mean 0, p
    1). An attack that the sweeps do not have is refused with exit 2 naming it."""
    header = "policy,train_seed,R,action_mode,attack,episode,nmac_events,min_separation,nmac_time,completed_flights," \
             "mean_delay,los_events,mean_flight_time,spawned,deferrals\n"
    for seed, nmac in ((0, {"first_order@teacher": 3, "random_sign": 1}), (1, {"first_order@teacher": 2, "random_sign": 4})):
        folder = tmp_path / f"seed{seed}" / "eval"
        folder.mkdir(parents=True)
        (folder / "config.yaml").write_text(f"eval_seed: {20000 + 1000 * seed}\nepisodes: 2\n"
                                            "attacks: [first_order@teacher, random_sign]\n")
        (folder / "episodes.csv").write_text(header + "".join(
            f"robust,{seed},0.95,greedy,{a},{e},{n},100,0,20,10,0,400,22,0\n" for a, n in nmac.items() for e in range(2)))
        (folder / "summary.csv").write_text("policy,R,action_mode,attack,completed_fraction\n")
    tool = load_tool("attack_table")
    assert tool.main([str(tmp_path), "--r", "0.95", "--suite", "first_order@teacher",
                      "--minus", "first_order@teacher", "random_sign"]) == 0
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in capsys.readouterr().out.splitlines()
            if line.startswith("| 0.95")]
    assert rows == [["0.95", "greedy", "robust", "2.50 (1)", "2.50 (1)", "1 of 2 (+2.00)"],
                    ["0.95", "greedy", "robust", "0.00 [-2.00, 2.00]", "1.000", "1 of 2"]]
    assert tool.main([str(tmp_path), "--suite", "first_order@teacher", "--minus", "first_order@teacher", "pgd@teacher"]) == 2
    assert "--minus: 'pgd@teacher' is not an attack of the sweeps" in capsys.readouterr().err


def test_scoreboard_row_by_hand(tmp_path, capsys):
    """``tools/scoreboard.py``: over two seeds, robust has 1 NMAC event per episode at R = 0.95 against
    nominal's 3 (ratio 1/3 with a degenerate CI, P(< nominal) 1) and 0 against neither's 1 at R = 0.5
    (P(< neither) 1); it has none at R = 0, the only low-R cell of these sweeps (2 of 2 found), flies
    10 s late with 0.95 of no control's flights, and greedy and sampled agree at every R. An unknown
    key, a folder that is not there or a number of episodes under 1 is refused with exit 2 naming it."""
    _hand_sweeps(tmp_path / "teachers", {"nominal": {0.0: 0, 0.5: 1, 0.95: 3}})
    _hand_sweeps(tmp_path / "stage", {"robust": {0.0: 0, 0.5: 0, 0.95: 1}, "neither": {0.0: 0, 0.5: 1, 0.95: 2}})
    spec = tmp_path / "board.yaml"
    spec.write_text("stages:\n  - {policy: robust, control: neither, seeds: [teachers], add: [stage], note: hand}\n")
    tool = load_tool("scoreboard")
    tool.main([str(spec)])
    out = capsys.readouterr().out.splitlines()
    assert len(out) == 3 and out[0].count(" | ") == out[2].count(" | ") == 13
    assert [c.strip() for c in out[2].strip("|").split("|")] == [
        "robust", "hand", "2 (0-1)", "4", "1.00 / 1.00", "0.33 [0.33, 0.33] / 0.33 [0.33, 0.33]", "2 of 2 found",
        "neither", "1.00 [1.00, 1.00] / 1.00 [1.00, 1.00]", "1.00 [1.00, 1.00] / 1.00 [1.00, 1.00]",
        "1.00 [1.00, 1.00] / 1.00 [1.00, 1.00]", "10 / 10", "0.95 / 0.95", "0, 0.5, 0.95"]
    for text, message in (("stages:\n  - {policy: robust, seeds: [teachers], colour: red}\n", "stages[0]: unknown key"),
                          ("stages:\n  - {policy: robust, seeds: [nowhere]}\n", "stages[0].seeds: "),
                          ("stages:\n  - {policy: robust, seeds: [teachers], episodes: 0}\n", "stages[0].episodes: 0")):
        spec.write_text(text)
        with pytest.raises(SystemExit) as exit_:
            tool.main([str(spec)])
        assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_exposure_by_hand(tmp_path, capsys):
    """``tools/exposure.py``: at R = 0.95 nominal has 6 NMAC events in 5 flight hours per episode and robust 2
    in 4, so the per-episode ratio is 1/3 and the per-flight-hour ratio (2 / 4) / (6 / 5) = 0.42, each with
    a degenerate CI; sweeps without ``flight_hours`` or without the R asked for are refused with exit 2."""
    _hand_sweeps(tmp_path / "teachers", {"nominal": {0.0: 0, 0.95: 6}}, hours={"nominal": 5.0})
    _hand_sweeps(tmp_path / "stage", {"robust": {0.0: 0, 0.95: 2}}, hours={"robust": 4.0})
    tool = load_tool("exposure")
    tool.main([str(tmp_path / "teachers"), "--add", str(tmp_path / "stage")])
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| robust")]
    assert [c.strip() for c in rows[0].strip("|").split("|")] == [
        "robust", "greedy", "2", "4.00", "2.00", "0.50", "0.33 [0.33, 0.33]", "0.42 [0.42, 0.42]"]
    _hand_sweeps(tmp_path / "old", {"nominal": {0.95: 1}})
    for argv, message in (([str(tmp_path / "teachers"), "--r", "0.5"], "--r: no episodes at R = 0.5"),
                          ([str(tmp_path / "old")], "has no flight_hours column")):
        with pytest.raises(SystemExit) as exit_:
            tool.main(argv)
        assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_headline_ratio_table_by_hand():
    """``headline.py --power``'s ratio table: a policy with half nominal's NMAC events in every episode of
    both seeds has IQM ratio 0.5 with CI [0.50, 0.50] (the seeds are drawn together); a policy on other
    training seeds than nominal's is left out."""
    rows = [{"policy": policy, "train_seed": seed, "R": 0.95, "action_mode": "greedy", "attack": "strongest",
             "episode": e, "nmac_events": scale * (4 * seed + e + 1)}
            for policy, scale, seeds in (("nominal", 2.0, (0, 1)), ("robust", 1.0, (0, 1)), ("other", 1.0, (2, 3)))
            for seed in seeds for e in range(4)]
    assert load_tool("headline").ratio_table(rows).splitlines()[2:] == ["| robust | 0.50 [0.50, 0.50] | n/a |"]


def test_a_policy_evaluated_alone_joins_a_sweep_of_the_same_traffic(tmp_path, capsys):
    """Rollouts are seeded by their place in the (R, episode) grid, not by the policy, so a policy
    evaluated alone gives the rows it has in a joint sweep (greedy and sampled); ``headline.py --add``
    joins such sweeps and refuses, with exit 2 naming the file and key, a sweep of other traffic."""
    args = ["episodes=2", "env.horizon=80", "progress=false", "plot=false", "action_modes=[greedy,sampled]",
            "corruption_probs=[0.0,1.0]", "bootstrap_reps=100", "max_batch=3", "workers=1"]
    for folder, policies in (("joint", "[nominal,robust]"), ("a", "[nominal]"), ("b", "[robust]")):
        run(parse_config(EvalConfig, args + [f"policies={policies}", f"run_dir={tmp_path / folder / 'seed0' / 'eval'}"]))
    headline = load_tool("headline")
    key = lambda r: tuple(sorted((k, str(v)) for k, v in r.items()))  # noqa: E731  (str: nan == nan)
    joint = headline.per_seed_sweeps([tmp_path / "joint"])[0]
    assert list(headline.per_seed_sweeps([tmp_path / "joint"], seeds=[0])) == [0]
    assert headline.per_seed_sweeps([tmp_path / "joint"], seeds=[1]) == {}  # ``--seeds``: only the seeds named
    joined = headline.per_seed_sweeps([tmp_path / "a", tmp_path / "b"])[0]
    assert {r["policy"] for r in joined[0]} == {"nominal", "robust"}
    assert sorted(map(key, joined[0])) == sorted(map(key, joint[0]))
    assert sorted(map(key, joined[1])) == sorted(map(key, joint[1]))
    run(parse_config(EvalConfig, args + ["policies=[robust]", "eval_seed=7", f"run_dir={tmp_path / 'c' / 'seed0' / 'eval'}"]))
    with pytest.raises(SystemExit) as error:
        headline.per_seed_sweeps([tmp_path / "a", tmp_path / "c"])
    assert error.value.code == 2 and "c/seed0/eval/config.yaml: eval_seed" in capsys.readouterr().err


def test_merge_sweeps_joins_the_attacks_of_sweeps_of_the_same_traffic(tmp_path, capsys):
    """tools/merge_sweeps.py: two sweeps of one grid with different attacks join into the sweep of all their
    attacks at once (the same rows, the strongest attack chosen over the union); a (policy, attack) in both
    has equal rows there. Other traffic, a policy without an attack, rows that differ, an unknown label and
    an existing --out are refused with exit 2 naming them, before --out is made."""
    args = ["episodes=2", "env.horizon=80", "progress=false", "plot=false", "action_modes=[greedy,sampled]",
            "corruption_probs=[0.0,1.0]", "bootstrap_reps=100", "max_batch=3", "workers=1"]
    for folder, policies, attacks in (("a", "[nominal,robust]", "[first_order@teacher,uniform]"),
                                      ("b", "[nominal,robust]", "[random_sign,uniform]"),
                                      ("all", "[nominal,robust]", "[first_order@teacher,uniform,random_sign]"),
                                      ("c", "[nominal,robust]", "[random_sign]", ), ("d", "[robust]", "[random_sign]"),
                                      ("f", "[robust]", "[random_sign]")):
        extra = {"c": ["eval_seed=7"], "f": ["labels=[nominal]"]}.get(folder, [])  # f: robust's weights as nominal
        run(parse_config(EvalConfig, args + extra + [f"policies={policies}", f"attacks={attacks}",
                                                     f"run_dir={tmp_path / folder}"]))
    merge = load_tool("merge_sweeps")
    call = lambda *sweeps, policies=("nominal", "robust"), out="m": merge.main(  # noqa: E731
        [a for s in sweeps for a in ("--sweep", str(tmp_path / s))] + ["--policies", *policies, "--out", str(tmp_path / out)])
    assert call("a", "b") == 0
    lines = lambda folder, name: sorted((tmp_path / folder / name).read_text().splitlines())  # noqa: E731
    assert lines("m", "episodes.csv") == lines("all", "episodes.csv")
    assert lines("m", "strongest.csv") == lines("all", "strongest.csv")
    assert yaml.safe_load((tmp_path / "m" / "config.yaml").read_text())["attacks"] == [
        "first_order@teacher", "uniform", "random_sign"]
    sources = list(csv.DictReader(open(tmp_path / "m" / "sources.csv")))
    assert {(r["attack"], Path(r["sweep"]).name) for r in sources} == {
        ("first_order@teacher", "a"), ("uniform", "a"), ("random_sign", "b")}
    # b again, its min_separation off in the last float32 bits, its flight_hours not recorded (empty: code before
    # that metric), its teacher a file gone since (read as the shipped name): it joins a as b does
    rows = (tmp_path / "b" / "episodes.csv").read_text().splitlines()
    (tmp_path / "g").mkdir()
    config = yaml.safe_load((tmp_path / "b" / "config.yaml").read_text())
    (tmp_path / "g" / "config.yaml").write_text(yaml.safe_dump(dict(config, teacher="/gone/worktree/nominal.pt")))
    column, blank = (rows[0].split(",").index(name) for name in ("min_separation", "flight_hours"))
    edit = lambda i, c: f"{float(c) * (1 + 1e-8)!r}" if i == column else "" if i == blank else c  # noqa: E731
    nudged = [rows[0]] + [",".join(edit(i, c) for i, c in enumerate(line.split(","))) for line in rows[1:]]
    (tmp_path / "g" / "episodes.csv").write_text("\n".join(nudged) + "\n")
    assert call("a", "g", out="mg") == 0
    assert lines("mg", "strongest.csv") == lines("m", "strongest.csv")
    # --rename: robust alone, labelled last
    assert merge.main(["--sweep", str(tmp_path / "m"), "--policies", "robust", "--rename", "robust=last",
                       "--out", str(tmp_path / "r")]) == 0
    assert lines("r", "episodes.csv")[:-1] == sorted(line.replace("robust,", "last,", 1) for line in
                                                     lines("m", "episodes.csv") if line.startswith("robust,"))
    assert yaml.safe_load((tmp_path / "r" / "config.yaml").read_text())["labels"] == ["last"]
    uniform = next(i for i, line in enumerate(rows) if ",uniform," in line)
    cells = rows[uniform].split(",")
    cells[6] = str(float(cells[6]) + 1)  # one more NMAC in one uniform row
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "config.yaml").write_text((tmp_path / "b" / "config.yaml").read_text())
    (tmp_path / "e" / "episodes.csv").write_text("\n".join(rows[:uniform] + [",".join(cells)] + rows[uniform + 1:]) + "\n")
    for sweeps, kwargs, message in ((("a", "c"), {}, "c/config.yaml: eval_seed = 7"),
                                    (("a", "d"), {}, "nominal has 0 of the 4 episodes of random_sign (greedy)"),
                                    (("a", "e"), {}, "e/episodes.csv: the row of"),
                                    (("a", "f"), {"policies": ("nominal",)}, "nominal's greedy rows at R = 0 differ"),
                                    (("a", "b"), {"policies": ("nominal", "ghost")}, "no --sweep holds every one of"),
                                    (("a", "b"), {}, "m exists")):
        with pytest.raises(SystemExit) as error:
            call(*sweeps, out="m" if message == "m exists" else "refused", **kwargs)
        assert error.value.code == 2 and message in capsys.readouterr().err
        assert not (tmp_path / "refused").exists()


def test_headline_pools_the_seeds_of_several_folders(tmp_path, capsys):
    """``headline.py A B``: B's training seeds join A's. Sweeps of different lengths are refused (exit 2,
    naming the file) unless ``--episodes N`` keeps the first N episodes of every cell; then each seed's
    strongest-attack means are those of its first N episodes, and the completed fractions (over all of
    a sweep's episodes) are left out. A seed found in two folders is refused."""
    args = ["env.horizon=80", "progress=false", "plot=false", "policies=[nominal]", "corruption_probs=[0.0,1.0]",
            "bootstrap_reps=100", "max_batch=3", "workers=1"]
    for folder, seed, episodes in (("a", 0, 3), ("b", 1, 2), ("c", 0, 2)):
        run(parse_config(EvalConfig, args + [f"episodes={episodes}", f"eval_seed={20000 + 1000 * seed}",
                                             f"run_dir={tmp_path / folder / f'seed{seed}' / 'eval'}"]))
    headline = load_tool("headline")
    a, b = tmp_path / "a", tmp_path / "b"
    for kwargs, message in (({}, "b/seed1/eval/config.yaml: episodes = 2, but"),
                            ({"episodes": 3}, "b/seed1/eval/config.yaml: episodes = 2, fewer than --episodes 3")):
        with pytest.raises(SystemExit) as error:
            headline.per_seed_sweeps([a], pooled=[b], **kwargs)
        assert error.value.code == 2 and message in capsys.readouterr().err
    with pytest.raises(SystemExit) as error:
        headline.per_seed_sweeps([a], pooled=[tmp_path / "c"])
    assert error.value.code == 2 and "training seed 0 is also in" in capsys.readouterr().err
    pooled = headline.per_seed_sweeps([a], pooled=[b], episodes=2)
    assert list(pooled) == [0, 1]
    first = [r for r in headline.per_seed_sweeps([a])[0][0] if r["episode"] < 2]
    text = lambda rows: [sorted((k, str(v)) for k, v in r.items()) for r in rows]  # noqa: E731  (str: nan == nan)
    assert text(pooled[0][0]) == text(first) and text(pooled[1][0]) == text(headline.per_seed_sweeps([b])[1][0])
    assert all(math.isnan(s["completed_fraction"]) for rows in pooled.values() for s in rows[1])
    means = headline.seed_means([a], pooled=[b], episodes=2)
    for seed, rows in ((0, first), (1, pooled[1][0])):
        at_1 = [r["nmac_events"] for r in rows if r["R"] == 1.0 and r["action_mode"] == "greedy"]
        assert len(at_1) == 2 and means[("nominal", "greedy")][1.0][seed] == pytest.approx(sum(at_1) / 2)
    assert headline.seed_means([a]) == {k: {r: {0: v[0]} for r, v in by_r.items() if 0 in v}
                                        for k, by_r in headline.seed_means([a], episodes=3).items()}
