"""Tests of torchrl_suas.io.checkpoint: atomic save, checked load, RNG capture."""

from __future__ import annotations

import random

import numpy as np
import pytest
import torch
from torchrl.data import Binary, Categorical, Composite, Unbounded

import torchrl_suas.io.checkpoint as ckpt
from torchrl_suas.models import make_actor_critic
from torchrl_suas.io.checkpoint import (
    CheckpointError,
    get_rng_state,
    load_checkpoint,
    load_state_dict_checked,
    save_checkpoint,
    set_rng_state,
)


def small_model(hidden=16, m=5):
    agents = Composite(
        observation=Unbounded(shape=(1, 2, 1 + m, 6)),
        intruder_mask=Binary(shape=(1, 2, 1 + m), dtype=torch.bool),
        shape=(1, 2),
    )
    return make_actor_critic(Composite(agents=agents, shape=(1,)), Categorical(3, shape=(1, 2)), hidden=hidden, heads=2)


def tensors_equal(a, b):
    if isinstance(a, torch.Tensor):
        return isinstance(b, torch.Tensor) and torch.equal(a, b)
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(tensors_equal(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(tensors_equal(x, y) for x, y in zip(a, b))
    return a == b


def test_round_trip(tmp_path):
    ac = small_model()
    optim = torch.optim.Adam(ac.operator.parameters(), lr=1e-3)
    state = {"model": ac.operator.state_dict(), "optim": optim.state_dict(), "step": 7, "rng": get_rng_state()}
    path = save_checkpoint(tmp_path / "run" / "ckpt.pt", state, metadata=ac.metadata())
    loaded = load_checkpoint(path, expected_metadata=ac.metadata())
    assert loaded["version"] == ckpt.CHECKPOINT_VERSION and loaded["metadata"] == ac.metadata()
    assert tensors_equal(loaded["state"], state)
    other = small_model()
    load_state_dict_checked(other.operator, loaded["state"]["model"])
    assert tensors_equal(other.operator.state_dict(), ac.operator.state_dict())


def test_failed_write_keeps_old_file_and_leaves_no_partial(tmp_path, monkeypatch):
    path = tmp_path / "ckpt.pt"
    save_checkpoint(path, {"x": torch.arange(3)})
    old_bytes = path.read_bytes()

    def broken_save(obj, f):
        f.write(b"partial garbage")
        raise OSError("disk full")

    monkeypatch.setattr(ckpt.torch, "save", broken_save)
    with pytest.raises(OSError, match="disk full"):
        save_checkpoint(path, {"x": torch.arange(5)})
    monkeypatch.undo()
    assert path.read_bytes() == old_bytes
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ckpt.pt"]
    assert torch.equal(load_checkpoint(path)["state"]["x"], torch.arange(3))


def test_unsafe_state_is_rejected_before_writing(tmp_path):
    path = tmp_path / "ckpt.pt"
    with pytest.raises(CheckpointError, match=r"\['bad'\].*ndarray"):
        save_checkpoint(path, {"ok": 1, "bad": np.zeros(3)})
    assert not path.exists() and list(tmp_path.iterdir()) == []


def test_missing_truncated_corrupt_and_wrong_format(tmp_path):
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        load_checkpoint(tmp_path / "nope.pt")
    path = save_checkpoint(tmp_path / "good.pt", {"w": torch.randn(1000)})
    data = path.read_bytes()
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(data[: len(data) // 2])
    with pytest.raises(CheckpointError, match="truncated.pt.*cannot be read"):
        load_checkpoint(truncated)
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a checkpoint" * 10)
    with pytest.raises(CheckpointError, match="garbage.pt"):
        load_checkpoint(garbage)
    plain = tmp_path / "plain.pt"
    torch.save({"model": {}}, plain)
    with pytest.raises(CheckpointError, match="wrong format"):
        load_checkpoint(plain)
    newer = tmp_path / "newer.pt"
    torch.save({"format": ckpt.CHECKPOINT_FORMAT, "version": 99, "metadata": {}, "state": {}}, newer)
    with pytest.raises(CheckpointError, match="version 99"):
        load_checkpoint(newer)


class _Arbitrary:  # not weights_only-loadable
    pass


def test_pickled_object_is_rejected(tmp_path):
    path = tmp_path / "obj.pt"
    torch.save({"format": ckpt.CHECKPOINT_FORMAT, "version": 1, "metadata": {}, "state": {"o": _Arbitrary()}}, path)
    with pytest.raises(CheckpointError, match="obj.pt"):
        load_checkpoint(path)


def test_mismatched_model_is_a_readable_error(tmp_path):
    ac16, ac32 = small_model(hidden=16), small_model(hidden=32)
    path = save_checkpoint(tmp_path / "c.pt", {"model": ac16.operator.state_dict()}, metadata=ac16.metadata())
    with pytest.raises(CheckpointError, match=r"config\.hidden: checkpoint has 16, expected 32"):
        load_checkpoint(path, expected_metadata=ac32.metadata())
    loaded = load_checkpoint(path)
    with pytest.raises(CheckpointError) as err:
        load_state_dict_checked(ac32.operator, loaded["state"]["model"], path=path)
    msg = str(err.value)
    assert "c.pt" in msg and "shape mismatch" in msg and "(32, 7)" in msg and "(16, 7)" in msg
    sd = dict(ac16.operator.state_dict())
    sd["extra.weight"] = sd.pop("module.2.module.0.bias")
    with pytest.raises(CheckpointError, match=r"missing keys: \['module.2.module.0.bias'\][\s\S]*unexpected keys: \['extra.weight'\]"):
        load_state_dict_checked(ac16.operator, sd)


def test_non_finite_weights_are_refused(tmp_path):
    """A NaN checkpoint would evaluate and print a plausible table: refused, naming file and tensor."""
    ac = small_model(hidden=16)
    sd = {k: v.clone() for k, v in ac.operator.state_dict().items()}
    first = next(k for k, v in sd.items() if v.is_floating_point())
    sd[first][..., 0] = float("nan")
    path = save_checkpoint(tmp_path / "nan.pt", {"model": sd}, metadata=ac.metadata())
    with pytest.raises(CheckpointError, match=rf"nan\.pt: model tensor '{first}' holds non-finite values"):
        load_state_dict_checked(ac.operator, load_checkpoint(path)["state"]["model"], path=path)


def _draws(gen):
    return (torch.rand(3).tolist(), torch.randn(2, generator=gen).tolist(), random.random(),
            random.gauss(0, 1), np.random.rand(2).tolist(), np.random.normal())


def test_rng_state_restores_the_same_draws(tmp_path):
    gen = torch.Generator().manual_seed(123)
    torch.manual_seed(0), random.seed(0), np.random.seed(0)
    random.gauss(0, 1), np.random.normal()  # leave cached gaussians in the states
    path = save_checkpoint(tmp_path / "rng.pt", {"rng": get_rng_state({"env": gen})})
    first = _draws(gen)
    set_rng_state(load_checkpoint(path)["state"]["rng"], {"env": gen})
    assert _draws(gen) == first
    with pytest.raises(CheckpointError, match="generators"):
        set_rng_state(load_checkpoint(path)["state"]["rng"])


def _train(model, optim, steps):
    for _ in range(steps):
        x = torch.randn(8, 4)
        loss = torch.nn.functional.dropout(model(x), 0.5).pow(2).mean()
        optim.zero_grad()
        loss.backward()
        optim.step()


def test_resumed_run_is_bit_identical(tmp_path):
    def fresh():
        torch.manual_seed(0)
        model = torch.nn.Linear(4, 2)
        return model, torch.optim.Adam(model.parameters(), lr=1e-2)

    model, optim = fresh()
    _train(model, optim, 6)
    reference = model.state_dict()

    model, optim = fresh()
    _train(model, optim, 3)
    save_checkpoint(tmp_path / "c.pt", {"model": model.state_dict(), "optim": optim.state_dict(), "rng": get_rng_state()})
    torch.manual_seed(999)  # clobber the global RNG
    model, optim = fresh()
    state = load_checkpoint(tmp_path / "c.pt")["state"]
    load_state_dict_checked(model, state["model"])
    optim.load_state_dict(state["optim"])
    set_rng_state(state["rng"])
    _train(model, optim, 3)
    assert tensors_equal(model.state_dict(), reference)
