"""Phase-2 recipe: robust PPO under R-contaminated observations (the paper's Algorithm 1).

``torchrl-suas robust teacher=<phase-1 checkpoint, run folder or shipped name> key=value ...``

It runs the phase-1 loop (:func:`torchrl_suas.training.loop.train`) with three parts swapped:

- env: :class:`~torchrl_suas.envs.AirspaceEnv` + :class:`~torchrl_suas.transforms.GPSSpoofTransform`
  driven by the frozen teacher critic ``V_phi_bar`` throughout (``eq:nominal_teacher_adv_state``;
  ``attack_target=policy_critic`` / ``policy_actor``, ours: by the critic / actor being trained,
  :mod:`torchrl_suas.training.adversary`);
- loss: :class:`~torchrl_suas.losses.RobustClipPPOLoss` with the frozen teacher actor
  ``pi_theta_bar`` (``eq:total_loss``); its value loss is on the observed, possibly corrupted,
  observation (``eq:robust_value_loss``), and GAE runs on the realised contaminated rollouts;
- hook: :class:`~torchrl_suas.training.curriculum.CurriculumHook` sets ``corruption_prob`` each
  iteration (Algorithm 1, line 7), ``staged`` (default) or ``sampled``.

The trained parameters ``(theta, phi)`` are freshly initialised, as in the paper (``warm_start=true``
copies the teacher instead). The composition is :func:`torchrl_suas.training.phases.train_robust`;
the schema is :class:`~torchrl_suas.training.config.RobustConfig`.
"""

from __future__ import annotations

from torchrl_suas.training.config import RobustConfig
from torchrl_suas.training.phases import train_robust

__all__ = ["RobustConfig", "run"]


def run(cfg: RobustConfig) -> dict:
    """The ``robust`` recipe (Algorithm 1, phase 2); returns :func:`~torchrl_suas.training.loop.train`'s summary."""
    return train_robust(cfg)
