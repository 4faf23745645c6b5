"""Losses: :class:`RobustClipPPOLoss` (``eq:full_actor_loss``, ``eq:total_loss``)."""

from torchrl_suas.losses.robust_ppo import RobustClipPPOLoss

__all__ = ["RobustClipPPOLoss"]
