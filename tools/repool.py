"""Recompute a finished ``reproduce`` run's cross-seed tables from its per-seed sweeps.

    python tools/repool.py <reproduce run folder>

reads the folder's ``config.yaml`` and every ``seed<k>/eval/{config.yaml,episodes.csv,summary.csv}``
(the files a reproduction keeps, e.g. in ``docs/results/paper-strongest-5``), pools them and rewrites
``results_all.csv`` and ``strongest.csv`` as ``reproduce`` does
(:func:`~torchrl_suas.recipes.reproduce.write_pooled`, with the current
:mod:`torchrl_suas.analysis.stats`), and replaces the report's "Robustness across training seeds"
section with :func:`~torchrl_suas.experiments.report.robustness_section` of the pooled cells, under
a line saying so. The sweeps themselves, the paper-protocol tables (``results.csv``: mean and std
over episodes), the figures (``python tools/headline.py <folder> --figure
<folder>/figures/fig_strongest.png`` redraws the strongest attack's) and the rest of ``report.md``
(its command and versions are the run's) stay as they are. This is for a run whose training stages
are not kept (``reproduce`` would run its sweeps again), after a change to the statistics; it needs
``pretrained=true``, whose policies (for the entropy table) are the shipped ones. Bad input: one line
naming the file, exit 2, before anything is written.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import yaml

from headline import per_seed_sweeps
from torchrl_suas.evaluation.suite import SUITES
from torchrl_suas.experiments.report import robustness_section
from torchrl_suas.experiments.reproduction import ReproduceConfig, shipped_policies
from torchrl_suas.recipes.reproduce import write_pooled
from torchrl_suas.runs.config import ConfigError, parse_config, with_added_defaults

SECTION = re.compile(r"^## Robustness across training seeds", re.MULTILINE)
NEXT_SECTION = re.compile(r"^## ", re.MULTILINE)
RECOMPUTED = ("Recomputed from the run's per-seed sweeps by `python tools/repool.py`, with the statistics of "
              "the code that ran the tool (the command and versions above are the run's).\n\n")


def _config(path: Path) -> ReproduceConfig:
    try:
        recorded = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ConfigError(f"{path}: not YAML ({str(err).splitlines()[0]})") from None
    if not isinstance(recorded, dict):
        raise ConfigError(f"{path}: expected a mapping of config keys")
    return parse_config(ReproduceConfig, values=with_added_defaults(recorded, ReproduceConfig))


def repool(folder: Path) -> Path:
    """Rewrite ``folder``'s pooled tables and the report's robustness section; returns the report's path."""
    config, report = folder / "config.yaml", folder / "report.md"
    for path in (config, report):
        if not path.is_file():
            raise ConfigError(f"{path}: not found (expected a finished reproduce run folder)")
    cfg = _config(config)
    if not cfg.pretrained:
        raise ConfigError(f"{config}: pretrained: false (the run's own checkpoints are not kept; expected pretrained=true)")
    seeds = [int(s) for s in cfg.resolved("seeds")]
    for seed in seeds:
        for name in ("config.yaml", "episodes.csv", "summary.csv"):
            if not (folder / f"seed{seed}" / "eval" / name).is_file():
                raise ConfigError(f"{folder / f'seed{seed}' / 'eval' / name}: not found (config.yaml seeds: {seeds})")
    text = report.read_text()
    start = SECTION.search(text)
    if start is None:
        raise ConfigError(f"{report}: no '## Robustness across training seeds' section")
    end = NEXT_SECTION.search(text, start.end())
    try:
        per_seed = per_seed_sweeps([folder], seeds)
    except KeyError as err:
        raise ConfigError(f"{folder}: a seed's episodes.csv or summary.csv lacks the column {err}") from None
    suite = list(SUITES[cfg.suite])
    cells, pooled = write_pooled(folder, per_seed, suite)
    section = robustness_section(cells, pooled, suite, {seed: shipped_policies(cfg, seed) for seed in seeds})
    heading, _, body = section.partition("\n")
    report.write_text(text[:start.start()] + heading + "\n\n" + RECOMPUTED + body.lstrip("\n")
                      + (text[end.start() - 1:] if end else ""))
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    args = parser.parse_args(argv)
    try:
        print(f"report: {repool(args.folder)}")
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
