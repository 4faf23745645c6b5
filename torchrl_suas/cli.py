"""Console entry point: ``torchrl-suas <recipe> [key=value ...]`` (Hydra-style overrides).

``torchrl-suas --help`` lists the recipes; ``torchrl-suas <recipe> --help`` prints its resolved
default config. A bad override is reported before any work starts, with exit status 2.
"""

from __future__ import annotations

import sys

from torchrl_suas.io.checkpoint import CheckpointError
from torchrl_suas.runs.config import ConfigError, one_line, parse_config, to_yaml
from torchrl_suas.recipes.registry import RECIPES


def _usage() -> str:
    lines = ["usage: torchrl-suas <recipe> [key=value ...]", "", "recipes:"]
    lines += [f"  {name:<10} {r.summary}" for name, r in RECIPES.items()]
    lines += ["", "`torchrl-suas <recipe> --help` shows the recipe's config and defaults."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    name, overrides = argv[0], argv[1:]
    if name not in RECIPES:
        print(f"torchrl-suas: unknown recipe {name!r}\n\n{_usage()}", file=sys.stderr)
        return 2
    schema, run = RECIPES[name].load()
    if any(o in ("-h", "--help") for o in overrides):
        print(f"# torchrl-suas {name}: {RECIPES[name].summary}\n{to_yaml(schema)}")
        return 0
    try:
        cfg = parse_config(schema, overrides)
    except (ConfigError, CheckpointError) as err:
        print(f"torchrl-suas {name}: config error: {one_line(err)}", file=sys.stderr)
        return 2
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
