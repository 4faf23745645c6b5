"""Files the library reads and writes: atomic, ``weights_only`` checkpoints (:mod:`.checkpoint`) and a
run folder's CSV logs (:mod:`.logs`)."""

from torchrl_suas.io.checkpoint import (
    CHECKPOINT_FORMAT,
    CHECKPOINT_VERSION,
    CheckpointError,
    check_metadata,
    get_rng_state,
    load_checkpoint,
    load_state_dict_checked,
    resolve_checkpoint,
    save_checkpoint,
    set_rng_state,
)
from torchrl_suas.io.logs import training_log_summary

__all__ = [
    "CHECKPOINT_FORMAT",
    "CHECKPOINT_VERSION",
    "CheckpointError",
    "check_metadata",
    "get_rng_state",
    "load_checkpoint",
    "load_state_dict_checked",
    "resolve_checkpoint",
    "save_checkpoint",
    "set_rng_state",
    "training_log_summary",
]
