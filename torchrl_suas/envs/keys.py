"""The tensordict keys of the airspace's multi-agent group: the one place they are defined.

:class:`~torchrl_suas.envs.AirspaceEnv` writes the per-aircraft entries under the group ``"agents"``
(a nested ``Composite`` of shape ``[*B, N]``, as in TorchRL's multi-agent envs); the models, the
transform, the losses and the training loop read and write the keys below.
"""

from __future__ import annotations

__all__ = [
    "AGENTS",
    "OBS_KEY",
    "OBSERVATION_KEY",
    "INTRUDER_MASK_KEY",
    "MASK_KEY",
    "ACTION_KEY",
    "REWARD_KEY",
    "DONE_KEY",
    "TERMINATED_KEY",
    "EMBEDDING_KEY",
    "LOGITS_KEY",
    "LOG_PROB_KEY",
    "VALUE_KEY",
    "ADVANTAGE_KEY",
    "VALUE_TARGET_KEY",
    "CLEAN_OBS_KEY",
    "ADV_OBS_KEY",
    "CORRUPTED_KEY",
    "TEACHER_LOGITS_KEY",
]

#: The multi-agent group.
AGENTS = "agents"

# ----------------------------------------------------------------------------- written by the env
#: Observation ``[*B, N, 1+m, 6]``: row 0 ownship ``[x, y, psi, v, d_g, u_-]``, rows 1..m intruders.
OBS_KEY = (AGENTS, "observation")
OBSERVATION_KEY = OBS_KEY
#: Real-row mask ``[*B, N, 1+m]`` (row 0: ownship active).
INTRUDER_MASK_KEY = (AGENTS, "intruder_mask")
#: Active-aircraft mask ``[*B, N]``.
MASK_KEY = (AGENTS, "mask")
#: ``Categorical(3)`` action ``[*B, N]``: 0 is -2.57 m/s, 1 hold, 2 +2.57 m/s.
ACTION_KEY = (AGENTS, "action")
#: ``eq:reward`` on the true next state, ``[*B, N, 1]``.
REWARD_KEY = (AGENTS, "reward")
DONE_KEY = (AGENTS, "done")
TERMINATED_KEY = (AGENTS, "terminated")

# ------------------------------------------------------------------------- written by the models
#: Shared encoder output ``[*B, N, 2*hidden]``.
EMBEDDING_KEY = (AGENTS, "embedding")
LOGITS_KEY = (AGENTS, "logits")
#: The name ``ClipPPOLoss`` reads as ``sample_log_prob``.
LOG_PROB_KEY = (AGENTS, "action_log_prob")
VALUE_KEY = (AGENTS, "state_value")

# --------------------------------------------------------------------------- written by training
ADVANTAGE_KEY = (AGENTS, "advantage")
VALUE_TARGET_KEY = (AGENTS, "value_target")
#: The frozen teacher's logits at the clean observation, cached once per batch for ``eq:anchor_kl``.
TEACHER_LOGITS_KEY = (AGENTS, "teacher_logits")

# ------------------------------------------------------ written by GPSSpoofTransform (its defaults)
#: The true (clean) observation ``S``.
CLEAN_OBS_KEY = (AGENTS, "observation_clean")
#: The adversarial observation ``Xi``, for every agent.
ADV_OBS_KEY = (AGENTS, "observation_adv")
#: Per-agent corruption flag ``[*B, N, 1]``.
CORRUPTED_KEY = (AGENTS, "corrupted")
