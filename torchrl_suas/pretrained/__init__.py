"""Pretrained policies shipped with the package (``torchrl-suas evaluate policies=[nominal,robust]``).

Each policy ``<name>`` is two files in this folder:

- ``<name>.pt``: a recipe checkpoint holding only the actor-critic weights and its architecture
  (loadable with :func:`torchrl_suas.recipes.policies.load_actor_critic`, ``weights_only=True``);
- ``<name>.json``: the resolved training config, the command that produced it, its training summary
  and the greedy actions it takes on ``reference_batch.pt`` (a fixed batch of observations), which
  ``tests/test_pretrained.py`` checks so that a model change that breaks a shipped policy fails CI.

:func:`export_policy` writes both from a training run's checkpoint.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

PRETRAINED_DIR = Path(__file__).resolve().parent
REFERENCE_BATCH = PRETRAINED_DIR / "reference_batch.pt"


def available() -> dict[str, Path]:
    """Shipped policy name -> checkpoint path."""
    return {p.stem: p for p in sorted(PRETRAINED_DIR.glob("*.pt")) if p != REFERENCE_BATCH}


def shipped_path(name: str) -> Path | None:
    return available().get(name)


def info(name: str) -> dict:
    return json.loads((PRETRAINED_DIR / f"{name}.json").read_text())


def make_reference_batch(path: Path = REFERENCE_BATCH, seed: int = 0, steps: int = 400) -> dict:
    """A fixed batch of airspace observations (no-control traffic after ``steps`` seconds)."""
    from torchrl_suas.envs import AirspaceEnv, NoControlPolicy

    env = AirspaceEnv(batch_size=[2], seed=seed)
    td = env.rollout(steps, NoControlPolicy(), break_when_any_done=False)[:, -1]
    batch = {"observation": td["next", "agents", "observation"].clone(),
             "intruder_mask": td["next", "agents", "intruder_mask"].clone(),
             "mask": td["next", "agents", "mask"].clone()}
    torch.save(batch, path)
    return batch


def greedy_actions(model, batch: dict) -> list:
    """Greedy actions of ``model`` (a ``SUASActorCritic``) on a reference batch, as nested lists."""
    from tensordict import TensorDict
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    td = TensorDict({"agents": TensorDict({k: batch[k] for k in ("observation", "intruder_mask", "mask")},
                                          batch_size=batch["mask"].shape)}, batch_size=batch["mask"].shape[:1])
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        actions = model.policy(td)["agents", "action"]
    return actions.masked_fill(~batch["mask"], -1).tolist()


def training_log_summary(run_dir: Path, last: int = 5) -> dict[str, float]:
    """Mean of the last ``last`` logged values of every scalar in a run's CSV logs (``logs/**.csv``)."""
    out = {}
    for path in sorted(Path(run_dir).glob("logs/**/scalars/**/*.csv")):
        rows = [line.split(",") for line in path.read_text().splitlines() if line.strip()]
        values = [float(r[1]) for r in rows[-last:] if len(r) > 1]
        if values:
            out[f"{path.parent.name}/{path.stem}"] = sum(values) / len(values)
    return out


def export_policy(checkpoint: str | Path, name: str, command: str, extra: dict | None = None) -> Path:
    """Copy the weights of a training ``checkpoint`` into the package as policy ``name``."""
    from torchrl_suas.envs import AirspaceEnv
    from torchrl_suas.recipes.checkpoint import load_checkpoint, save_checkpoint
    from torchrl_suas.recipes.policies import MODEL_STATE_KEY, load_actor_critic

    payload = load_checkpoint(checkpoint)
    state = payload["state"]
    out = PRETRAINED_DIR / f"{name}.pt"
    save_checkpoint(out, {MODEL_STATE_KEY: state[MODEL_STATE_KEY]}, metadata=payload["metadata"])
    batch = torch.load(REFERENCE_BATCH, weights_only=True) if REFERENCE_BATCH.is_file() else make_reference_batch()
    model = load_actor_critic(out, AirspaceEnv(batch_size=[batch["mask"].shape[0]]))
    record = {"name": name, "source_checkpoint": str(checkpoint), "command": command,
              "recipe": payload["metadata"].get("recipe"), "config": state.get("config"),
              "counters": state.get("counters"),
              "training_log_summary": training_log_summary(Path(checkpoint).resolve().parent.parent),
              "reference_greedy_actions": greedy_actions(model, batch),
              **(extra or {})}
    (PRETRAINED_DIR / f"{name}.json").write_text(json.dumps(record, indent=1, default=str))
    return out
