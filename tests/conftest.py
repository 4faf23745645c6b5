"""Fixtures shared by test modules."""

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def bs(tmp_path_factory):
    """BlueSky started once per test process (its state is global), in a temporary working folder:
    it must not write ``~/bluesky``."""
    from torchrl_suas.envs.bluesky_env import start_bluesky

    home_folder = Path.home() / "bluesky"
    existed = home_folder.exists()
    sim = start_bluesky(tmp_path_factory.mktemp("bluesky"))
    assert existed or not home_folder.exists(), "BlueSky wrote ~/bluesky"
    return sim
