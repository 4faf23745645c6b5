"""Airspace environment of the paper (Section II, Fig. 1), its configuration and its keys (:mod:`.keys`)."""

from torchrl_suas.envs.airspace import AirspaceEnv
from torchrl_suas.envs.baselines import NoControlPolicy, RandomPolicy
from torchrl_suas.envs.config import ScenarioConfig
from torchrl_suas.envs.keys import ACTION_KEY, INTRUDER_MASK_KEY, MASK_KEY, OBS_KEY, REWARD_KEY
from torchrl_suas.envs.routes import Route, RouteNetwork, paper_network

__all__ = [
    "ACTION_KEY",
    "INTRUDER_MASK_KEY",
    "MASK_KEY",
    "OBS_KEY",
    "REWARD_KEY",
    "AirspaceEnv",
    "NoControlPolicy",
    "RandomPolicy",
    "Route",
    "RouteNetwork",
    "ScenarioConfig",
    "paper_network",
]
