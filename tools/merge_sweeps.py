"""Join sweeps of the same traffic that ran different attacks into one sweep of the union of their attacks.

    python tools/merge_sweeps.py --sweep docs/results/tuned-strongest-100/seed0/eval \\
        --sweep docs/results/warm-d005-x2-sel-seeds0-4/seed0/eval \\
        --sweep docs/results/extended-suite-seeds0-4/gradient-free/seed0 --policies nominal warm_d005_x2_sel \\
        --out /work/runs/joined/seed0/eval

Each ``--sweep`` is a finished ``evaluate`` run folder (``config.yaml``, ``episodes.csv``). ``evaluate``
seeds every rollout by its place in the (R, episode) grid, not by the policy or the attack, so sweeps with
the same ``eval_seed``, ``episodes``, ``corruption_probs``, ``max_batch``, ``simulator``, ``env``,
``action_modes`` and teacher (the same weights) met the same airspaces, and their rows of one policy join
into one sweep. The config of the first ``--sweep`` that holds every policy of ``--policies`` (labels) is
the joined sweep's, with ``attacks`` the union of the sweeps' entries in order of first appearance in
``--sweep`` order (ties between entries, and R = 0, go to the first: list the suite's sweeps first). A
(policy, attack) pair found in several sweeps must have equal rows there (evaluation is deterministic);
every policy must have every attack of the union in every cell, and, where the grid has R = 0 and greedy
actions, the same rows there under every attack (no attack acts at R = 0: a check that the sweeps hold
the same weights under a label, whatever file they were read from). The joined rows keep the columns that
every sweep has (a metric added to ``evaluate`` later is left out) and are analysed as
``evaluate`` analyses a sweep (:func:`~torchrl_suas.evaluation.sweep.analyse`: each cell's strongest
attack over the union, CIs, completed fractions against no control on the same airspaces) and written
as its outputs in ``--out`` (a new folder), with ``sources.csv`` saying which sweep gave each (policy,
attack). ``--rename OLD=NEW`` labels policy ``OLD`` ``NEW`` in the joined sweep, e.g. a checkpoint that is
both a run's chosen and its last one, written under either name. The learned adversary of each policy
(``adversaries``, for ``pa_ad@adversary``) comes from the sweep that ran it. Bad input: one line naming the argument or
file, exit 2, before ``--out`` is made.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import sys
from pathlib import Path

import yaml
from headline import SAME_TRAFFIC as JOINED_TRAFFIC
from headline import sweep_entries

from torchrl_suas.analysis.stats import episode_key
from torchrl_suas.analysis.tables import read_episodes_csv, write_csv
from torchrl_suas.evaluation.config import EvalConfig
from torchrl_suas.evaluation.sweep import analyse, write_outputs
from torchrl_suas.runs.config import ConfigError, checkpoint_path, parse_config, to_yaml

#: the settings that fix a sweep's airspaces and cells: ``headline.py``'s but the attacks, which differ here
#: (the teacher is compared by its weights)
SAME_TRAFFIC = tuple(key for key in JOINED_TRAFFIC if key != "attacks")


def _fail(message: str) -> None:
    print(f"merge_sweeps.py: {message}", file=sys.stderr)
    sys.exit(2)


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _same(a: dict, b: dict) -> bool:
    """Equal rows, numbers up to float32 rounding (relative 1e-6: code versions may round a metric such as
    ``min_separation`` in its last bit), NaN equal to NaN (no completed flight: a NaN delay), and an empty
    value (a metric the code of an earlier sweep did not record, e.g. ``flight_hours``) equal to any."""
    def close(x, y) -> bool:
        if x is None or y is None:
            return True
        if isinstance(x, float) and isinstance(y, float):
            return (math.isnan(x) and math.isnan(y)) or math.isclose(x, y, rel_tol=1e-6, abs_tol=1e-9)
        return x == y
    return a.keys() == b.keys() and all(close(a[k], b[k]) for k in a)


def _teacher(spec: str) -> Path:
    """The teacher file a sweep's config names; a path that is gone (a worktree removed since) is read as
    the shipped policy of its file name."""
    try:
        return checkpoint_path(spec, "teacher")
    except ConfigError:
        return checkpoint_path(Path(spec).stem, "teacher")


def read_sweep(folder: Path) -> tuple[dict, list[dict]]:
    """``(config.yaml as a dict, episode rows)`` of a finished sweep; exit 2 naming the file otherwise."""
    for name in ("config.yaml", "episodes.csv"):
        if not (folder / name).is_file():
            _fail(f"--sweep: {folder / name} not found (not a finished evaluate run folder)")
    return yaml.safe_load((folder / "config.yaml").read_text()), read_episodes_csv(folder / "episodes.csv")


def _directors(sweeps: list[tuple[Path, dict, list[dict]]], policies: list[str]) -> list[str]:
    """The learned adversary of every joined policy (``adversaries``, for ``pa_ad@adversary``), from the
    sweeps that ran one; empty when none did."""
    found: dict[str, str] = {}
    for _, config, _ in sweeps:
        if config.get("adversaries"):
            cells = parse_config(EvalConfig, values={**config, "resume": ""}).policy_cells()
            for (label, _), director in zip(cells, config["adversaries"]):
                found.setdefault(label, str(director))
    return [found.get(p, "") for p in policies] if found else []


def merge(sweeps: list[tuple[Path, dict, list[dict]]], policies: list[str]) -> tuple[dict, list[dict], list[dict]]:
    """``(the joined config, the joined rows, sources.csv rows)``; a ValueError (or ConfigError) naming the
    file and the key or the (policy, attack) that does not join."""
    base = None
    for folder, config, found in sweeps:
        if set(policies) <= {r["policy"] for r in found}:
            base = (folder, config)
            break
    if base is None:
        raise ValueError(f"--policies: no --sweep holds every one of {policies}")
    first_dir, first = base
    labels = [label for label, _ in parse_config(EvalConfig, values={**first, "resume": ""}).policy_cells()]
    teacher = _digest(_teacher(str(first["teacher"])))
    columns = set.intersection(*(set(found[0]) if found else set() for _, _, found in sweeps))
    attacks: list[str] = []
    taken: dict[tuple[str, str], Path] = {}
    rows: dict[tuple, dict] = {}
    for folder, config, found in sweeps:
        for key in SAME_TRAFFIC:
            if config.get(key) != first.get(key):
                raise ValueError(f"{folder / 'config.yaml'}: {key} = {config.get(key)!r}, but {first_dir / 'config.yaml'} "
                                 f"has {first.get(key)!r} (not the same traffic)")
        if _digest(_teacher(str(config["teacher"]))) != teacher:
            raise ValueError(f"{folder / 'config.yaml'}: teacher {config['teacher']!r} is not the weights of "
                             f"{first_dir / 'config.yaml'}'s teacher {first['teacher']!r}")
        attacks += [a for a in sweep_entries(config) if a not in attacks]
        for row in found:
            if row["policy"] not in policies:
                continue
            row = {k: v for k, v in row.items() if k in columns}
            key = episode_key(row)
            if key in rows:  # the first sweep's row is kept
                if not _same(rows[key], row):
                    raise ValueError(f"{folder / 'episodes.csv'}: the row of {row['policy']}, {row['attack']}, R = "
                                     f"{row['R']:g}, {row['action_mode']}, episode {row['episode']} differs from "
                                     f"{taken[(row['policy'], row['attack'])] / 'episodes.csv'}'s")
                continue
            rows[key] = row
            taken.setdefault((row["policy"], row["attack"]), folder)
    by_cell: dict[tuple, dict[tuple, dict]] = {}  # (policy, attack, mode) -> {(R, episode): row}
    for r in rows.values():
        by_cell.setdefault((r["policy"], r["attack"], r["action_mode"]), {})[(float(r["R"]), r["episode"])] = r
    cells = {(float(r), e) for r in first["corruption_probs"] for e in range(int(first["episodes"]))}
    for policy in policies:
        for attack in attacks:
            for mode in first["action_modes"]:
                have = set(by_cell.get((policy, attack, mode), {}))
                if have != cells:
                    raise ValueError(f"--policies: {policy} has {len(have)} of the {len(cells)} episodes of "
                                     f"{attack} ({mode}) in the sweeps given")
    if 0.0 in {float(r) for r in first["corruption_probs"]} and "greedy" in first["action_modes"]:
        for policy in policies:  # at R = 0 no attack acts: greedy, every attack gives the same flights
            clean = {a: {e: dict(row, attack="") for (r, e), row in by_cell[(policy, a, "greedy")].items() if r == 0.0}
                     for a in attacks}
            odd = next((a for a in attacks if not all(_same(clean[a][e], row) for e, row in clean[attacks[0]].items())),
                       None)
            if odd is not None:
                raise ValueError(f"--policies: {policy}'s greedy rows at R = 0 differ between {attacks[0]} "
                                 f"({taken[(policy, attacks[0])]}) and {odd} ({taken[(policy, odd)]}); no attack acts "
                                 "there, so these are not one policy on the same traffic")
    index = [labels.index(p) for p in policies]
    config = dict(first, attacks=attacks, policies=[first["policies"][i] for i in index], labels=policies,
                  adversaries=_directors(sweeps, policies))
    sources = [{"policy": p, "attack": a, "sweep": str(taken[(p, a)])} for p in policies for a in attacks]
    return config, sorted(rows.values(), key=lambda r: (policies.index(r["policy"]), attacks.index(r["attack"]),
                                                        r["action_mode"], r["R"], r["episode"])), sources


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sweep", action="append", required=True, type=Path,
                        help="a finished evaluate run folder (repeat; one holds every policy)")
    parser.add_argument("--policies", nargs="+", required=True, help="the labels to join")
    parser.add_argument("--out", required=True, type=Path, help="a new folder")
    parser.add_argument("--rename", nargs="*", default=[], metavar="OLD=NEW", help="relabel policies")
    args = parser.parse_args(argv)
    if args.out.exists():
        _fail(f"--out: {args.out} exists (a merged sweep is written to a new folder)")
    rename = dict(item.partition("=")[::2] for item in args.rename)
    bad = next((k for k, v in rename.items() if k not in args.policies or not v), None)
    if bad is not None:
        _fail(f"--rename: {bad!r} is not OLD=NEW with OLD one of --policies {args.policies}")
    try:
        sweeps = [(folder, *read_sweep(folder)) for folder in args.sweep]
        config, rows, sources = merge(sweeps, args.policies)
        name = lambda p: rename.get(p, p)  # noqa: E731
        config["labels"] = [name(p) for p in config["labels"]]
        rows = [dict(r, policy=name(r["policy"])) for r in rows]
        sources = [dict(r, policy=name(r["policy"])) for r in sources]
        cfg = parse_config(EvalConfig, values={**config, "run_dir": str(args.out), "resume": "", "plot": False})
    except (ValueError, ConfigError) as err:
        _fail(str(err))
    results = analyse(cfg, rows)
    args.out.mkdir(parents=True)
    (args.out / "config.yaml").write_text(to_yaml(cfg))
    write_csv(args.out / "sources.csv", sources)
    print(write_outputs(cfg, args.out, rows, results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
