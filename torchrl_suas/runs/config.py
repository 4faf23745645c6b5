"""One config system for every recipe: OmegaConf structured configs with Hydra-style overrides.

Each recipe declares a dataclass schema; :func:`parse_config` merges ``key=value`` overrides (the
Hydra command-line grammar, e.g. ``episodes=20 env.horizon=500 corruption_probs=[0,0.5]``) into it.
A typo, a wrong type or a bad value raises :class:`ConfigError` naming the key *before* any work
starts. The scenario section ``env`` holds :class:`~torchrl_suas.envs.ScenarioConfig` overrides and is
validated by constructing it.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import torch
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from torchrl_suas.envs import AirspaceEnv, ScenarioConfig
from torchrl_suas.io.checkpoint import CheckpointError, resolve_checkpoint
from torchrl_suas.models.loading import load_actor_critic
from torchrl_suas.pretrained import policy_path


class ConfigError(ValueError):
    """A recipe config is invalid (unknown key, wrong type or out-of-range value)."""


@dataclass
class LoggerConfig:
    """torchrl loggers: ``csv`` (default), ``wandb`` (offline by default: no network needed) or ``none``."""

    backend: str = "csv"
    project: str = "torchrl-suas"
    wandb_mode: str = "offline"

    def __post_init__(self):
        check(self.backend in ("csv", "wandb", "none"), "logger.backend", "one of csv, wandb, none", self.backend)
        check(self.wandb_mode in ("offline", "online", "disabled"), "logger.wandb_mode",
              "one of offline, online, disabled", self.wandb_mode)


#: ``backend=`` of the recipes that spread independent work (``evaluate``, ``ablate``, ``reproduce``):
#: ``local`` (this machine's processes, ``workers``) or ``ray`` (Ray tasks, ``ray.*``).
BACKENDS = ("local", "ray")
#: ``ray.address``: empty, ``auto``, ``ray://<host>:<port>`` (Ray Client) or ``<host>:<port>`` (a GCS).
_RAY_ADDRESS = re.compile(r"^(auto|(ray://)?[A-Za-z0-9_.\-]+:[0-9]{1,5})$")


@dataclass
class RayConfig:
    """Ray settings of ``backend=ray`` (:mod:`torchrl_suas.runs.ray_backend`).

    address: empty: a local Ray instance started for the run and shut down after it; ``auto``: the
        cluster that ``ray start`` runs on this machine; ``ray://<head>:10001``: Ray Client;
        ``<head>:6379``: a cluster's GCS address.
    num_cpus_per_task: CPUs Ray reserves for each task (a training stage, an evaluation rollout
        chunk); a task runs that many torch threads unless ``threads`` is set.
    max_retries: how often Ray reruns a task whose worker process died (a training task resumes from
        its stage's latest checkpoint).
    """

    address: str = ""
    num_cpus_per_task: float = 1.0
    max_retries: int = 3

    def __post_init__(self):
        check(not self.address or bool(_RAY_ADDRESS.match(self.address)), "ray.address",
              "empty (a local Ray instance), auto, ray://<host>:<port> or <host>:<port>", self.address)
        check(self.num_cpus_per_task > 0, "ray.num_cpus_per_task", "> 0", self.num_cpus_per_task)
        check(self.max_retries >= 0, "ray.max_retries", ">= 0", self.max_retries)


def check_backend(backend: str, key: str = "backend") -> None:
    """``backend`` is one of :data:`BACKENDS`, and Ray is installed if it is ``ray``."""
    check(backend in BACKENDS, key, f"one of {', '.join(BACKENDS)}", backend)
    if backend == "ray" and importlib.util.find_spec("ray") is None:
        raise ConfigError(f"{key}: ray needs Ray, which is not installed here "
                          "(pip install -c constraints.txt -e '.[distributed]')")


@dataclass
class RecipeConfig:
    """Fields every recipe has."""

    run_dir: str = ""  # empty: outputs/<recipe>/<timestamp>; an existing one holding a run is refused
    overwrite: bool = False  # run_dir holding a run: move its content aside (never deleted) and start afresh
    seed: int = 0
    device: str = "cpu"
    threads: int = 0  # torch intra-op threads; 0 keeps torch's default
    progress: bool = True
    env: dict = field(default_factory=dict)  # ScenarioConfig overrides
    logger: LoggerConfig = field(default_factory=LoggerConfig)

    def __post_init__(self):
        check_finite(self)
        check(self.threads >= 0, "threads", ">= 0", self.threads)
        _check_device(self.device)
        check(self.seed >= 0, "seed", "an int >= 0 (numpy's SeedSequence seeds every episode from it)", self.seed)
        scenario(self)  # validates env.*

    def scenario(self) -> ScenarioConfig:
        return scenario(self)


def one_line(err: Exception) -> str:
    """An error's message on one line (a multi-line list of problems joined with ``; ``)."""
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    return " ".join(lines[:1]) + ("" if len(lines) < 2 else " " + "; ".join(lines[1:]))


def _check_device(device: str) -> None:
    try:
        kind = torch.device(device).type
    except (RuntimeError, TypeError, ValueError):
        raise ConfigError(f"device: must be a torch device such as cpu or cuda, got {device!r}") from None
    check(kind != "cuda" or torch.cuda.is_available(), "device", "cpu on this machine (CUDA is not available)", device)


def checkpoint_path(spec: str, key: str, shipped: bool = True) -> Path:
    """The checkpoint a config value names: a file, a run folder's ``checkpoints/latest.pt`` or (with
    ``shipped``) a shipped policy name; a ConfigError naming ``key`` otherwise."""
    found = policy_path(spec) if shipped else resolve_checkpoint(spec)
    if found is None:
        allowed = "an existing checkpoint file or run folder" + (" or a shipped policy name" if shipped else "")
        raise ConfigError(f"{key}: must be {allowed}, got {str(spec)!r}")
    return found


def check_loadable(path: str | Path, scenario: ScenarioConfig, key: str):
    """Load ``path`` for an airspace of ``scenario``; a ConfigError naming ``key`` and the file if it
    is not a trained actor-critic that can act there (so a run refuses it before any work)."""
    try:
        return load_actor_critic(path, AirspaceEnv(scenario, batch_size=[1]))
    except CheckpointError as err:
        raise ConfigError(f"{key}: {one_line(err)}") from None


def check_finite(cfg, prefix: str = "") -> None:
    """A :class:`ConfigError` ``"<key>: must be finite, got inf"`` for the first float field of ``cfg``
    (or of a dataclass field of it, as ``<field>.<key>``) that is NaN or infinite."""
    for f in dataclasses.fields(cfg):
        value = getattr(cfg, f.name)
        if dataclasses.is_dataclass(value):
            check_finite(value, f"{prefix}{f.name}.")
        elif isinstance(value, float):
            check(math.isfinite(value), f"{prefix}{f.name}", "finite", value)


def check(cond: bool, key: str, allowed: str, value) -> None:
    """Raise :class:`ConfigError` ``"<key>: must be <allowed>, got <value>"`` unless ``cond``."""
    if not cond:
        raise ConfigError(f"{key}: must be {allowed}, got {value!r}")


def scenario(cfg: RecipeConfig) -> ScenarioConfig:
    """Build the :class:`ScenarioConfig` of ``cfg.env``; unknown fields and bad values are ConfigErrors."""
    return scenario_of(cfg.env)


def scenario_of(env: dict, key: str = "env") -> ScenarioConfig:
    """Build the :class:`ScenarioConfig` of the overrides ``env``; unknown fields and bad values are
    ConfigErrors naming ``<key>.<field>``."""
    env = dict(env)
    valid = {f.name for f in dataclasses.fields(ScenarioConfig) if f.name != "network"}
    unknown = sorted(set(env) - valid)
    if unknown:
        raise ConfigError(f"{key}.{unknown[0]}: unknown scenario field; valid fields: {', '.join(sorted(valid))}")
    if isinstance(env.get("arrival_rate"), list):
        env["arrival_rate"] = tuple(env["arrival_rate"])
    try:
        return ScenarioConfig(**env)
    except ValueError as err:
        raise ConfigError(str(err).replace("ScenarioConfig.", f"{key}.")) from None


def parse_config(schema: type, overrides: list[str] | tuple[str, ...] = (), values: dict | None = None):
    """Merge ``values`` (e.g. a YAML file's) and then Hydra-style ``key=value`` overrides into
    ``schema``, and return a validated instance."""
    base = OmegaConf.structured(schema)
    bad = [o for o in overrides if "=" not in o]
    if bad:
        raise ConfigError(f"override {bad[0]!r}: expected key=value (e.g. episodes=20)")
    try:
        merged = OmegaConf.merge(base, values or {}, OmegaConf.from_dotlist(list(overrides)))
        return OmegaConf.to_object(merged)
    except OmegaConfBaseException as err:
        key = getattr(err, "full_key", None) or "config"
        raise ConfigError(f"{key}: {_first_line(err)}") from None


def to_yaml(cfg) -> str:
    """YAML of a config instance, or of a schema class's defaults (not validated: ``--help``)."""
    return OmegaConf.to_yaml(OmegaConf.structured(cfg))


def to_dict(cfg) -> dict[str, Any]:
    return OmegaConf.to_container(OmegaConf.structured(cfg), resolve=True)


def with_added_defaults(recorded: dict[str, Any], schema: type) -> dict[str, Any]:
    """``recorded`` (a config dict written earlier) plus the default of every top-level field of
    ``schema`` it lacks: a field added to a schema later, left at its default, computes what the
    older code computed, so it does not invalidate older records and checkpoints."""
    out = dict(recorded)
    for f in dataclasses.fields(schema):
        if f.name in out:
            continue
        if f.default is not dataclasses.MISSING:
            out[f.name] = f.default
        elif f.default_factory is not dataclasses.MISSING:  # e.g. a nested group such as collector.*
            value = f.default_factory()
            out[f.name] = to_dict(value) if dataclasses.is_dataclass(value) else value
    return out


def config_differences(recorded: dict[str, Any], cfg, mutable: tuple[str, ...]) -> list[str]:
    """``key: recorded ..., this run has ...`` for every top-level field (but those in ``mutable``)
    where ``recorded`` (with :func:`with_added_defaults`) and ``cfg`` differ: what forbids a resume."""
    found, current = with_added_defaults(recorded, type(cfg)), to_dict(cfg)
    return [f"{key}: recorded {found.get(key, '<missing>')!r}, this run has {current.get(key, '<missing>')!r}"
            for key in sorted(set(found) | set(current))
            if key not in mutable and found.get(key, "<missing>") != current.get(key, "<missing>")]


def save_resolved(cfg, run_dir: Path) -> Path:
    """Write the resolved config to ``<run_dir>/config.yaml`` (every output folder holds one)."""
    path = Path(run_dir) / "config.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(to_yaml(cfg))
    return path


def _first_line(err: Exception) -> str:
    return str(err).strip().splitlines()[0]
