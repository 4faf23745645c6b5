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
