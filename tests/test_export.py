"""``torchrl-suas export``: the actor as ONNX / torch.export, against the TorchRL policy (issue: actor export)."""

from __future__ import annotations

import ast
import contextlib
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch

from torchrl_suas import pretrained
from torchrl_suas.cli import main
from torchrl_suas.envs import AirspaceEnv, ScenarioConfig
from torchrl_suas.io.checkpoint import save_checkpoint
from torchrl_suas.models import export as export_lib
from torchrl_suas.models import make_actor_critic
from torchrl_suas.models.export import ExportCheck, check_onnx
from torchrl_suas.pretrained import reference_rows
from torchrl_suas.models.loading import checkpoint_metadata

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "onnx_inference.py"
POLICIES = ("nominal", "robust")


def _cli(*args: str) -> tuple[int, str]:
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(["export", *args])
    return status, out.getvalue()


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """The shipped nominal and robust policies, exported to ONNX by the command (which checks them)."""
    root = tmp_path_factory.mktemp("onnx")
    files = {}
    for name in POLICIES:
        status, printed = _cli(f"policy={name}", "format=onnx", f"out={root / name}.onnx")
        assert status == 0
        files[name] = (root / f"{name}.onnx", printed)
    return files


def _reference():
    batch = torch.load(pretrained.REFERENCE_BATCH, weights_only=True)
    observation, intruder_mask = reference_rows()
    return batch, observation, intruder_mask


@pytest.mark.parametrize("name", POLICIES)
def test_onnx_matches_the_torch_policy_on_shipped_policies(exported, name):
    path, printed = exported[name]
    assert "check ok: onnxruntime" in printed and "34,563 parameters" in printed, printed
    batch, observation, intruder_mask = _reference()
    model = pretrained.load(name)
    n = observation.shape[0]
    assert n >= 20  # the active aircraft of reference_batch.pt
    result = check_onnx(path, model, observation, intruder_mask, sizes=(n, 1, 7))
    assert result.sizes == (n, 1, 7) and result.max_abs_diff <= 1e-5 and result.actions_equal, result

    # the greedy actions of pretrained.greedy_actions (the shipped record's protocol), row for row,
    # at two values of the dynamic n
    expected = torch.tensor(pretrained.greedy_actions(model, batch))[batch["mask"]].numpy()
    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    for rows in (slice(None), slice(3, 4)):
        logits = session.run(["logits"], {"observation": observation[rows].numpy(),
                                          "intruder_mask": intruder_mask[rows].numpy()})[0]
        assert logits.shape == (len(expected[rows]), 3)
        np.testing.assert_array_equal(logits.argmax(-1), expected[rows])
    inputs = {i.name: (i.shape, i.type) for i in session.get_inputs()}
    assert inputs == {"observation": (["n", 6, 6], "tensor(float)"), "intruder_mask": (["n", 6], "tensor(bool)")}
    proto = onnx.load(str(path))
    props = {p.key: p.value for p in proto.metadata_props}
    assert not any(node.metadata_props for node in proto.graph.node)  # no stack traces with local paths
    assert props["torchrl_suas.policy"] == name and "-2.57, 0, 2.57 m/s" in props["torchrl_suas.output"]


def test_pt2_export_loads_and_matches(tmp_path):
    out = tmp_path / "nominal.pt2"
    status, printed = _cli("policy=nominal", "format=pt2", f"out={out}")
    assert status == 0 and "check ok: torch.export program" in printed, printed
    module = torch.export.load(str(out)).module()
    batch, observation, intruder_mask = _reference()
    model = pretrained.load("nominal")
    expected = torch.tensor(pretrained.greedy_actions(model, batch))[batch["mask"]]
    for rows in (slice(None), slice(0, 1), slice(5, 10)):
        with torch.no_grad():
            logits = module(observation[rows], intruder_mask[rows])
            reference = export_lib.ActorLogits(model)(observation[rows], intruder_mask[rows])
        torch.testing.assert_close(logits, reference, atol=1e-5, rtol=0)
        assert torch.equal(logits.argmax(-1), expected[rows])


BAD = [
    (["banana=1"], "banana"),
    (["format=tflite", "out=a.tflite"], "format:"),
    ([], "out:"),
    (["out=a.pt2"], "out:"),  # format=onnx
    (["policy=no_such_policy", "out=a.onnx"], "policy:"),
    (["policy=nominal", "out=a.onnx", "env.max_intruders=3"], "policy:"),
    (["out=a.onnx", "atol=0"], "atol:"),
    (["out=a.onnx", "env.dt=abc"], "env.dt"),
]


@pytest.mark.parametrize("args, fragment", BAD, ids=[" ".join(a) or "no-out" for a, _ in BAD])
def test_bad_input_is_one_line_exit_2_and_creates_nothing(tmp_path, monkeypatch, capsys, args, fragment):
    monkeypatch.chdir(tmp_path)
    status = main(["export", *args])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(err) == 1 and fragment in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_onnx_without_the_export_extra_is_a_config_error(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("torchrl_suas.recipes.export.missing_packages", lambda fmt: ["onnxscript"])
    monkeypatch.chdir(tmp_path)
    assert main(["export", "out=a.onnx"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "format:" in err[0] and "[export]" in err[0], err
    assert list(tmp_path.iterdir()) == []


def test_an_existing_out_is_refused_unless_overwrite(tmp_path, capsys):
    out = tmp_path / "sub" / "robust.pt2"
    out.parent.mkdir()
    out.write_bytes(b"keep me")
    assert main(["export", "format=pt2", f"out={out}"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "out:" in err[0] and "overwrite=true" in err[0], err
    assert out.read_bytes() == b"keep me"
    assert main(["export", "format=pt2", f"out={out}", "overwrite=true"]) == 0
    assert torch.export.load(str(out)).module() is not None
    assert sorted(p.name for p in out.parent.iterdir()) == ["robust.pt2"]  # no temporary file left


def test_a_failed_check_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setattr(export_lib, "_compare", lambda *a, **k: ExportCheck((1,), 1.0, 1, 1e-5))
    model = pretrained.load("nominal")
    observation, intruder_mask = reference_rows()
    with pytest.raises(RuntimeError, match="not written"):
        export_lib.export_actor(model, tmp_path / "a.pt2", "pt2", observation, intruder_mask)
    assert list(tmp_path.iterdir()) == []


def test_another_airspace_is_checked_on_its_own_traffic(tmp_path):
    """A policy for m = 3 intruders does not fit reference_batch.pt (1 + 5 rows): its check rows come
    from no-control traffic of its own airspace."""
    scenario = ScenarioConfig(max_intruders=3, n_slots=8, horizon=60, min_headway=2.0, arrival_rate=0.3)
    model = make_actor_critic(AirspaceEnv(scenario, batch_size=[1]), hidden=16, heads=2)
    ckpt = save_checkpoint(tmp_path / "m3.pt", {"model": model.operator.state_dict()},
                           metadata=checkpoint_metadata(model, "train"))
    observation, intruder_mask = reference_rows(scenario)
    assert observation.shape[1:] == (4, 6) and observation.shape[0] >= 1
    env = ["env.max_intruders=3", "env.n_slots=8", "env.horizon=60", "env.min_headway=2", "env.arrival_rate=0.3"]
    status, printed = _cli(f"policy={ckpt}", "format=pt2", f"out={tmp_path / 'm3.pt2'}", *env)
    assert status == 0 and "check ok" in printed and "observation [n, 4, 6]" in printed, printed


def test_example_needs_only_numpy_and_onnxruntime(exported):
    tree = ast.parse(EXAMPLE.read_text())
    imported = {alias.name.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.Import)
                for alias in node.names}
    imported |= {node.module.split(".")[0] for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    assert imported - set(sys.stdlib_module_names) == {"numpy", "onnxruntime"}, imported

    path, _ = exported["robust"]
    observation = EXAMPLE.parent / "aircraft_observation.npz"
    data = np.load(observation)
    logits, actions = export_lib._torch_reference(pretrained.load("robust"), torch.from_numpy(data["observation"])[None],
                                                  torch.from_numpy(data["intruder_mask"])[None])
    no_torch = "import sys, runpy; sys.modules['torch'] = None; sys.argv = sys.argv[1:]; runpy.run_path(sys.argv[0], run_name='__main__')"
    for extra, expect in (([f"--observation={observation}"], f"speed command: {export_lib.SPEED_COMMANDS[int(actions[0])]:+.2f} m/s"),
                          (["--steps=30"], "closest approach")):
        run = subprocess.run([sys.executable, "-c", no_torch, str(EXAMPLE), str(path), *extra],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 0, run.stderr
        assert expect in run.stdout, run.stdout
