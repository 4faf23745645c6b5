"""Console entry point: ``torchrl-suas <recipe> [options] [key=value ...]`` (Hydra-style overrides).

``torchrl-suas --help`` lists the recipes; ``torchrl-suas <recipe> --help`` prints its default config
(``torchrl_suas/conf/<recipe>.yaml``). Options (:mod:`torchrl_suas.runs.compose`):

- ``--config-dir <dir> --config-name <name>``: start from ``<dir>/<name>.yaml`` (a copy of a shipped
  YAML, or a run folder's ``config.yaml``) instead of the shipped file;
- ``--cfg job``: print the resolved config and exit (nothing is run or written);
- ``-m`` / ``--multirun``: a Hydra sweep (``seed=0,1,2``): one job per combination, run one after
  another in ``<sweep folder>/<k>`` (the sweep folder is ``run_dir``, default
  ``outputs/<recipe>-multirun/<timestamp>``), listed in ``<sweep folder>/multirun.yaml``.

A bad option or override is reported in one line, naming the key, before any work starts (exit 2).
"""

from __future__ import annotations

import sys
from pathlib import Path

from omegaconf import OmegaConf

from torchrl_suas.io.checkpoint import CheckpointError
from torchrl_suas.recipes.registry import RECIPES
from torchrl_suas.runs.compose import CONF_DIR, compose_config, sweep_jobs
from torchrl_suas.runs.config import ConfigError, one_line, to_yaml
from torchrl_suas.runs.run_folder import check_run_dir, new_default_folder

_VALUED = ("--config-dir", "--config-name", "--cfg")


def _usage() -> str:
    lines = ["usage: torchrl-suas <recipe> [--config-dir DIR --config-name NAME] [--cfg job] [-m] [key=value ...]",
             "", "recipes:"]
    width = max(10, *map(len, RECIPES))
    lines += [f"  {name:<{width}} {r.summary}" for name, r in RECIPES.items()]
    lines += ["", "`torchrl-suas <recipe> --help` shows the recipe's config and defaults."]
    return "\n".join(lines)


def _split(args: list[str]) -> tuple[dict, list[str]]:
    """``(options, overrides)``; a ConfigError for an unknown option or one without its value."""
    options, overrides, i = {}, [], 0
    while i < len(args):
        arg = args[i]
        name, eq, value = arg.partition("=")
        if name in _VALUED:
            if not eq:
                if i + 1 >= len(args):
                    raise ConfigError(f"{name}: needs a value")
                i, value = i + 1, args[i + 1]
            options[name] = value
        elif arg in ("-m", "--multirun"):
            options["--multirun"] = True
        elif arg.startswith("-"):
            raise ConfigError(f"{arg}: unknown option (options: {', '.join(_VALUED)}, -m/--multirun, --help)")
        else:
            overrides.append(arg)
        i += 1
    if options.get("--cfg", "job") != "job":
        raise ConfigError(f"--cfg: must be job, got {options['--cfg']!r}")
    if "--config-name" in options and "--config-dir" not in options:
        raise ConfigError("--config-name: give --config-dir as well (the shipped files are conf/<recipe>.yaml)")
    return options, overrides


def _multirun(name: str, schema, run, options: dict, overrides: list[str]) -> None:
    """Validate every job of the sweep, then run them one after another in the sweep folder."""
    jobs = sweep_jobs(overrides)
    compose = dict(config_dir=options.get("--config-dir"), config_name=options.get("--config-name"))
    run_dirs = {o.split("=", 1)[1] for job in jobs for o in job if o.startswith("run_dir=")}
    if len(run_dirs) > 1:
        raise ConfigError("run_dir: one sweep folder for the whole multirun, not a sweep over run_dir")
    for job in jobs:  # every job's config is checked before any folder is made
        compose_config(schema, name, [o for o in job if not o.startswith("run_dir=")], **compose)
    if run_dirs:
        sweep = Path(run_dirs.pop())
        check_run_dir(str(sweep))
        sweep.mkdir(parents=True, exist_ok=True)
    else:
        sweep = new_default_folder(f"{name}-multirun")
    listing = {"recipe": name, "overrides": overrides,
               "jobs": [{"run_dir": str(sweep / str(k)), "overrides": job} for k, job in enumerate(jobs)]}
    (sweep / "multirun.yaml").write_text(OmegaConf.to_yaml(OmegaConf.create(listing)))
    print(f"torchrl-suas {name}: multirun of {len(jobs)} jobs in {sweep}", file=sys.stderr)
    for k, job in enumerate(jobs):
        job = [o for o in job if not o.startswith("run_dir=")] + [f"run_dir={sweep / str(k)}"]
        run(compose_config(schema, name, job, **compose))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    name, args = argv[0], argv[1:]
    if name not in RECIPES:
        print(f"torchrl-suas: unknown recipe {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    schema, run = RECIPES[name].load()
    if any(a in ("-h", "--help") for a in args):
        print(f"# torchrl-suas {name}: {RECIPES[name].summary} ({CONF_DIR / (name + '.yaml')})\n{to_yaml(schema)}")
        return 0
    try:
        options, overrides = _split(args)
        if options.get("--multirun"):
            _multirun(name, schema, run, options, overrides)
            return 0
        cfg = compose_config(schema, name, overrides, options.get("--config-dir"), options.get("--config-name"))
    except (ConfigError, CheckpointError) as err:
        print(f"torchrl-suas {name}: config error: {one_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"torchrl-suas {name}: interrupted", file=sys.stderr)
        return 130
    if "--cfg" in options:
        print(to_yaml(cfg), end="")
        return 0
    try:
        run(cfg)
    except (ConfigError, CheckpointError) as err:  # found when the run checks its folder or checkpoints
        print(f"torchrl-suas {name}: {one_line(err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # the recipe has said what it kept
        print(f"torchrl-suas {name}: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
