"""Recipe configs as Hydra YAML: the shipped files, a user's copy, and multirun sweeps.

``torchrl_suas/conf/`` holds one YAML per recipe (``train.yaml``, ``robust.yaml``, ...: every field
of the recipe's schema with its default) and the reproduction presets (``conf/preset/<name>.yaml``).
A run's config is composed in three layers, each validated by the recipe's dataclass schema (so a
bad value is a :class:`~torchrl_suas.runs.config.ConfigError` naming its key, before any work):

1. the schema's defaults;
2. a YAML file: ``conf/<recipe>.yaml``, or ``--config-name <name>`` from ``--config-dir <dir>``
   (composed by Hydra, so a user's file may use a ``defaults:`` list); a run folder's
   ``config.yaml`` is such a file, so ``--config-dir <run> --config-name config run_dir=<new>``
   reruns a run;
3. ``key=value`` overrides (Hydra's grammar).

:func:`sweep_jobs` expands Hydra sweep overrides (``seed=0,1,2``, ``lr=range(...)``, ``choice(...)``)
into the overrides of every job, the cartesian product in Hydra's ``BasicSweeper`` order.
"""

from __future__ import annotations

import itertools
from pathlib import Path
from typing import Any

from hydra import compose, initialize_config_dir
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from torchrl_suas.runs.config import ConfigError, parse_config

__all__ = ["CONF_DIR", "PRESET_DIR", "compose_config", "load_yaml", "load_presets", "sweep_jobs"]

#: The shipped YAML configs.
CONF_DIR = Path(__file__).resolve().parent.parent / "conf"
#: The reproduction presets, one YAML each (``preset=<name>`` of ``reproduce`` and ``ablate``).
PRESET_DIR = CONF_DIR / "preset"


def load_yaml(config_dir: str | Path, config_name: str) -> dict[str, Any]:
    """The config ``<config_dir>/<config_name>.yaml`` composed by Hydra (its ``defaults:`` list
    resolved), as a plain dict; a ConfigError naming the file if it cannot be read."""
    directory = Path(config_dir).resolve()
    path = directory / f"{Path(config_name).stem}.yaml"
    if not path.is_file():
        raise ConfigError(f"--config-name: no {path.name} in {directory}")
    try:
        with initialize_config_dir(config_dir=str(directory), version_base=None):
            composed = compose(config_name=Path(config_name).stem)
    except (HydraException, OmegaConfBaseException) as err:
        raise ConfigError(f"{path}: {str(err).strip().splitlines()[0]}") from None
    out = OmegaConf.to_container(composed, resolve=True)
    out.pop("hydra", None)
    return out


def compose_config(schema: type, recipe: str, overrides: list[str] | tuple[str, ...] = (),
                   config_dir: str | Path | None = None, config_name: str | None = None):
    """The validated config of ``recipe``: schema defaults, then the YAML file (``conf/<recipe>.yaml``
    or the user's), then ``overrides``. A key of the file that the schema lacks, or a bad value, is a
    ConfigError naming the key and the file."""
    directory = Path(config_dir) if config_dir else CONF_DIR
    name = config_name or recipe
    values = load_yaml(directory, name)
    source = directory / f"{Path(name).stem}.yaml"
    try:
        OmegaConf.merge(OmegaConf.structured(schema), values)
    except OmegaConfBaseException as err:
        key = getattr(err, "full_key", None) or "config"
        raise ConfigError(f"{key} (in {source}): {str(err).strip().splitlines()[0]}") from None
    return parse_config(schema, overrides, values=values)


def sweep_jobs(overrides: list[str] | tuple[str, ...]) -> list[list[str]]:
    """The overrides of every job of a Hydra multirun: each sweep override (``key=a,b``,
    ``range(...)``, ``choice(...)``) contributes one of its values, in cartesian-product order with
    the last key varying fastest (as Hydra's ``BasicSweeper``)."""
    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
    except HydraException as err:
        raise ConfigError(f"override: {str(err).strip().splitlines()[0]}") from None
    axes = []
    for override in parsed:
        key = override.get_key_element()
        if override.is_sweep_override():
            axes.append([f"{key}={value}" for value in override.sweep_string_iterator()])
        else:
            axes.append([f"{key}={override.get_value_element_as_str()}"])
    return [list(job) for job in itertools.product(*axes)]


def load_presets() -> dict[str, dict[str, Any]]:
    """Every ``conf/preset/<name>.yaml``: preset name -> its values. A preset with ``base: <name>``
    is that preset's values with its own merged on top."""
    def load(name: str) -> DictConfig:
        node = OmegaConf.load(PRESET_DIR / f"{name}.yaml")
        assert isinstance(node, DictConfig), name
        base = node.pop("base", None)
        return OmegaConf.merge(load(base), node) if base else node

    return {path.stem: OmegaConf.to_container(load(path.stem), resolve=True)
            for path in sorted(PRESET_DIR.glob("*.yaml"))}
