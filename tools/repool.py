"""Recompute a finished ``reproduce`` run's cross-seed tables from its per-seed sweeps.

    python tools/repool.py <reproduce run folder>

reads the folder's ``config.yaml`` and every ``seed<k>/eval/{episodes,summary}.csv`` (the files a
reproduction keeps, e.g. in ``docs/results/paper-strongest-5``), pools them as ``reproduce`` does
(:func:`~torchrl_suas.analysis.tables.pool_seeds`, with the current :mod:`torchrl_suas.analysis.stats`),
rewrites ``results_all.csv`` and ``strongest.csv``, and replaces the report's "Robustness across
training seeds" section with :func:`~torchrl_suas.experiments.report.robustness_section` of the pooled
cells. The sweeps themselves, the paper-protocol tables (``results.csv``: mean and std over episodes)
and the rest of ``report.md`` stay as they are. This is for a run whose training stages are not kept
(``reproduce`` would run its sweeps again), after a change to the statistics; it needs
``pretrained=true``, whose policies (for the entropy table) are the shipped ones.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml

from headline import per_seed_sweeps
from torchrl_suas.analysis.tables import pool_seeds, write_csv
from torchrl_suas.evaluation.suite import SUITES
from torchrl_suas.experiments.report import robustness_section
from torchrl_suas.experiments.reproduction import ReproduceConfig, shipped_policies
from torchrl_suas.runs.config import ConfigError, parse_config, with_added_defaults

SECTION = "## Robustness across training seeds"


def repool(folder: Path) -> Path:
    """Rewrite ``folder``'s pooled tables and the report's robustness section; returns the report's path."""
    config, report = folder / "config.yaml", folder / "report.md"
    for path in (config, report):
        if not path.is_file():
            raise ConfigError(f"{path}: not found (expected a finished reproduce run folder)")
    cfg = parse_config(ReproduceConfig, values=with_added_defaults(yaml.safe_load(config.read_text()), ReproduceConfig))
    if not cfg.pretrained:
        raise ConfigError(f"{config}: pretrained: false (the run's own checkpoints are not kept; expected pretrained=true)")
    seeds = [int(s) for s in cfg.resolved("seeds")]
    per_seed = per_seed_sweeps([folder], seeds)
    missing = sorted(set(seeds) - set(per_seed))
    if missing:
        raise ConfigError(f"{folder}/seed{missing[0]}/eval/episodes.csv: not found (config.yaml seeds: {seeds})")
    suite = list(SUITES[cfg.suite])
    table, cells, pooled = pool_seeds(per_seed, suite)
    text = report.read_text()
    start = text.find(SECTION)
    if start < 0:
        raise ConfigError(f"{report}: no '{SECTION}' section")
    end = text.find("\n## ", start + len(SECTION))
    section = robustness_section(cells, pooled, suite, {seed: shipped_policies(cfg, seed) for seed in seeds})
    write_csv(folder / "results_all.csv", cells)
    write_csv(folder / "strongest.csv", table)
    report.write_text(text[:start] + section + (text[end:] if end >= 0 else ""))
    return report


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", type=Path)
    args = parser.parse_args()
    try:
        print(f"report: {repool(args.folder)}")
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        sys.exit(2)


if __name__ == "__main__":
    main()
