"""The paper's reward, ``eq:reward``: r(S_{t+1}, u_t) = sum_{j=1}^m q(d_oj(S_{t+1})) + g(u_t)."""

from __future__ import annotations

import torch

from torchrl_suas.envs.config import ScenarioConfig


def separation_penalty(distance: torch.Tensor, config: ScenarioConfig) -> torch.Tensor:
    """q(d) of Section IV-A.

    q(d) = 0                        if d > d_r
         = -alpha + beta d          if d_pz < d <= d_r   (loss of separation)
         = -alpha + beta d - c_NMAC if d <= d_pz         (NMAC)

    ``distance`` may contain ``inf`` for absent intruders (mapped to 0).
    """
    los = -config.alpha + config.beta * distance
    nmac = los - config.c_nmac
    inside = torch.where(distance <= config.nmac_radius, nmac, los)
    return torch.where(distance > config.detection_radius, torch.zeros_like(distance), inside)


def control_penalty(speed_change: torch.Tensor, config: ScenarioConfig) -> torch.Tensor:
    """g(u) = -lambda_u (u / Delta v)^2 of Section IV-A, with u in m/s."""
    return -config.lambda_u * (speed_change / config.speed_delta) ** 2


def reward(intruder_distance: torch.Tensor, speed_change: torch.Tensor, config: ScenarioConfig) -> torch.Tensor:
    """``eq:reward`` for a batch: ``intruder_distance [..., m]`` (inf if absent), ``speed_change [...]``."""
    return separation_penalty(intruder_distance, config).sum(-1) + control_penalty(speed_change, config)
