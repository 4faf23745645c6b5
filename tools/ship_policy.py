"""Ship a trained policy: copy a training checkpoint's weights into ``torchrl_suas/pretrained/``.

    python tools/ship_policy.py <checkpoint> <name> "<command that trained it>" [--extra key=value ...]

writes ``<name>.pt`` (weights and architecture only) and ``<name>.json`` (config, counters, the
command, a summary of the training log, and the greedy actions on ``reference_batch.pt``, which
``tests/test_pretrained.py`` checks).
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path

import torch

from torchrl_suas.envs import AirspaceEnv
from torchrl_suas.io.checkpoint import load_checkpoint, save_checkpoint
from torchrl_suas.models.loading import MODEL_STATE_KEY, load_actor_critic
from torchrl_suas.pretrained import PRETRAINED_DIR, REFERENCE_BATCH, greedy_actions, no_control_batch
from torchrl_suas.io.logs import training_log_summary


def make_reference_batch(path: Path = REFERENCE_BATCH, seed: int = 0, steps: int = 400) -> dict:
    """Write the fixed batch of airspace observations (no-control traffic after ``steps`` seconds)."""
    batch = no_control_batch(seed=seed, steps=steps)
    torch.save(batch, path)
    return batch


def export_policy(checkpoint: str | Path, name: str, command: str, extra: dict | None = None) -> Path:
    """Copy the weights of a training ``checkpoint`` into the package as policy ``name``."""
    payload = load_checkpoint(checkpoint)
    state = payload["state"]
    out = PRETRAINED_DIR / f"{name}.pt"
    save_checkpoint(out, {MODEL_STATE_KEY: state[MODEL_STATE_KEY]}, metadata=payload["metadata"])
    batch = torch.load(REFERENCE_BATCH, weights_only=True) if REFERENCE_BATCH.is_file() else make_reference_batch()
    model = load_actor_critic(out, AirspaceEnv(batch_size=[batch["mask"].shape[0]]))
    record = {"name": name, "source_checkpoint": str(checkpoint), "command": command,
              "recipe": payload["metadata"].get("recipe"), "config": state.get("config"),
              "counters": state.get("counters"),
              "training_log_summary": training_log_summary(Path(checkpoint).resolve().parent.parent,
                                                           up_to=state["counters"]["agent_transitions"]),
              "reference_greedy_actions": greedy_actions(model, batch),
              **(extra or {})}
    (PRETRAINED_DIR / f"{name}.json").write_text(json.dumps(record, indent=1, default=str))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("checkpoint")
    parser.add_argument("name")
    parser.add_argument("command", help="the command that trained it (recorded in <name>.json)")
    parser.add_argument("--extra", nargs="*", default=[], metavar="KEY=VALUE", help="more fields of <name>.json")
    args = parser.parse_args()
    extra = dict(item.split("=", 1) for item in args.extra)
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).resolve().parent).stdout.strip()  # the commit of this code
    if commit:
        extra.setdefault("shipped_by_commit", commit)
    print(export_policy(args.checkpoint, args.name, args.command, extra))


if __name__ == "__main__":
    main()
