"""Shipped pretrained policies: load, match the current model code, same greedy actions as recorded."""

import pytest
import torch

from torchrl_suas.envs import AirspaceEnv
from torchrl_suas.pretrained import REFERENCE_BATCH, available, greedy_actions, info
from torchrl_suas.models.loading import load_actor_critic

SHIPPED = sorted(available())


def test_paper_policies_are_shipped():
    assert {"nominal", "robust"} <= set(SHIPPED), f"shipped: {SHIPPED}"
    assert REFERENCE_BATCH.is_file()


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_policy_loads_and_acts_as_recorded(name):
    batch = torch.load(REFERENCE_BATCH, weights_only=True)
    model = load_actor_critic(available()[name], AirspaceEnv(batch_size=[batch["mask"].shape[0]]))
    record = info(name)
    assert greedy_actions(model, batch) == record["reference_greedy_actions"]
    assert record["command"].startswith("torchrl-suas ")
    assert record["counters"]["agent_transitions"] >= 1


def test_training_log_of_shipped_and_trained_checkpoints(tmp_path):
    from torchrl_suas.experiments.report import _entropy_table
    from torchrl_suas.pretrained import shipped_path, training_log

    shipped = shipped_path("nominal_tuned")
    assert training_log(shipped) == info("nominal_tuned")["training_log_summary"]
    run = tmp_path / "run"  # a run folder: the mean of the last 5 logged values
    (run / "logs" / "train" / "scalars" / "loss").mkdir(parents=True)
    (run / "logs" / "train" / "scalars" / "loss" / "entropy.csv").write_text(
        "".join(f"{i},{v}\n" for i, v in enumerate([9.0, 1.0, 1.0, 0.5, 0.5, 0.5])))
    (run / "checkpoints").mkdir()
    assert training_log(run / "checkpoints" / "final.pt") == {"loss/entropy": pytest.approx(0.7)}
    table = _entropy_table({0: {"nominal": str(shipped)}, 1: {"robust": str(run / "checkpoints" / "final.pt")}},
                           ["nominal", "robust"])
    entropy = info("nominal_tuned")["training_log_summary"]["loss/entropy"]
    assert f"| nominal | 0 | `nominal_tuned` | {entropy:.3f} |" in table  # the evaluated policy, not `nominal`
    assert "| robust | 1 |" in table and "| 0.700 |" in table
