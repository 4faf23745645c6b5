"""The paper's reward, ``eq:reward``: r(S_{t+1}, u_t) = sum_{j=1}^m q(d_oj(S_{t+1})) + g(u_t), and an
optional delay term of ours (``ScenarioConfig.lambda_delay``, 0 by default)."""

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


def delay_penalty(speed: torch.Tensor, config: ScenarioConfig) -> torch.Tensor:
    """The optional delay term (*ours*, ``lambda_delay``; 0 in the paper's reward):

    -lambda_delay * dt * max(0, 1 - v / v_cruise),   v the airspeed after the step.

    Over a flight never faster than cruise its sum is ``-lambda_delay`` times the delay in seconds
    (flight time minus length / v_cruise, in calm air): sum_t dt (1 - v_t / v_c) = T - L / v_c.
    Flying faster than cruise earns nothing, so the term does not reward racing.
    """
    return -config.lambda_delay * config.dt * torch.clamp(1.0 - speed / config.cruise_speed, min=0.0)


def reward(intruder_distance: torch.Tensor, speed_change: torch.Tensor, config: ScenarioConfig,
           speed: torch.Tensor | None = None) -> torch.Tensor:
    """``eq:reward`` for a batch: ``intruder_distance [..., m]`` (inf if absent), ``speed_change [...]``,
    plus :func:`delay_penalty` of ``speed [...]`` (the airspeed after the step) when ``lambda_delay > 0``."""
    r = separation_penalty(intruder_distance, config).sum(-1) + control_penalty(speed_change, config)
    if config.lambda_delay > 0:
        if speed is None:
            raise ValueError("reward: lambda_delay > 0 needs the airspeed after the step (speed=)")
        r = r + delay_penalty(speed, config)
    return r
