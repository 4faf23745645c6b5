"""How reliable is checkpoint selection on validation traffic? A split-half study of ``select_checkpoint.py`` runs.

    python tools/selection_reliability.py seed0=docs/results/robust-warm-d005-sel-strongest-100/seed0 seed1=... \\
        --splits 200 --windows 0 1 2

For each run (``label=<select_checkpoint.py --out folder>``, read: ``validation/episodes.csv`` and
``validation/config.yaml``, whose ``attacks`` order breaks ties of the strongest attack), each of
``--splits`` random splits of the validation episodes into two halves A and B (the same split for
every checkpoint, cell and attack: the traffic stays paired) scores every checkpoint on each half
with the rule of ``torchrl_suas.evaluation.selection`` (``validation_scores`` of the half's
strongest-attack rows), then measures on the held-out half B:

- ``rho``: Spearman's rank correlation of the checkpoints' A and B scores (over the splits where
  neither half scores every checkpoint the same; NaN if there is none);
- ``w<k>``: the B score of the checkpoint that ``select`` picks from A scores averaged over the
  checkpoint and its ``k`` neighbours on each side (``w0`` is the shipped rule);
- ``last``: the B score of the run's last checkpoint (stopping at the end, no selection);
- ``random``: the mean B score over the checkpoints (picking one at random);
- ``oracle``: the lowest B score (the best that any rule could reach on B);
- ``agree``: the fraction of splits where ``w0`` on A picks the checkpoint that ``w0`` picks on all
  the episodes.

Every column is the mean over the splits; the last row is the mean over the runs. Selection from
half the episodes is noisier than from all of them, so the gaps it shows are those of a rule with
half the validation budget.

``--held-out label=<folder>`` (the same labels; a ``select_checkpoint.py --out`` folder of the same
run's checkpoints on other traffic) adds a transfer table, from both folders' ``selection.csv``:
``rho`` of the validation and held-out scores, and the held-out score of the validation choice
(``chosen``), of the last checkpoint, of a random pick and of the held-out best (``oracle``).

``--out`` also writes the split-half table as CSV. Bad input: one line naming the argument or file,
exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from torchrl_suas.analysis.tables import read_episodes_csv, rows_table, strongest_rows, write_csv
from torchrl_suas.evaluation.selection import read_selection, select, selection_folders, validation_scores


def smoothed(scores: list[dict], window: int) -> list[dict]:
    """``scores`` with each ``score`` replaced by its mean over the candidate and its ``window``
    neighbours on each side (in iteration order; fewer at the ends)."""
    out = []
    for i, row in enumerate(scores):
        near = scores[max(0, i - window): i + window + 1]
        out.append(dict(row, score=sum(r["score"] for r in near) / len(near)))
    return out


def half_scores(rows: list[dict], order: list[str], episodes: set[int]) -> list[dict]:
    """``validation_scores`` of the episodes ``episodes`` only."""
    return validation_scores(strongest_rows([r for r in rows if r["episode"] in episodes], order)[0])


def study(rows: list[dict], order: list[str], splits: int, windows: list[int], max_delay: float,
          rng: np.random.Generator) -> dict[str, float]:
    """The columns of the module docstring for one run's validation episode ``rows``."""
    from scipy.stats import spearmanr

    episodes = sorted({r["episode"] for r in rows})
    if len(episodes) < 2:
        raise ValueError(f"{len(episodes)} validation episode(s): a split needs two")
    full, _ = select(half_scores(rows, order, set(episodes)), max_delay)
    acc: dict[str, list[float]] = {}
    for _ in range(splits):
        perm = rng.permutation(episodes)
        half_a = set(int(e) for e in perm[: len(episodes) // 2])
        a = half_scores(rows, order, half_a)
        b = {row["iteration"]: row["score"] for row in half_scores(rows, order, set(episodes) - half_a)}
        xa, xb = [row["score"] for row in a], [b[row["iteration"]] for row in a]
        if len(set(xa)) > 1 and len(set(xb)) > 1:  # a constant half has no ranking
            acc.setdefault("rho", []).append(float(spearmanr(xa, xb)[0]))
        for window in windows:
            chosen, _ = select(smoothed(a, window), max_delay)
            acc.setdefault(f"w{window}", []).append(b[chosen["iteration"]])
            if window == 0:
                acc.setdefault("agree", []).append(float(chosen["iteration"] == full["iteration"]))
        acc.setdefault("last", []).append(b[max(b)])
        acc.setdefault("random", []).append(float(np.mean(list(b.values()))))
        acc.setdefault("oracle", []).append(min(b.values()))
    rho = float(np.mean(acc.pop("rho", [np.nan])))
    return {"candidates": float(len(b)), "episodes": float(len(episodes)), "rho": rho,
            **{k: float(np.mean(v)) for k, v in acc.items()}}


def transfer(validation: dict[int, float], chosen: int, held_out: dict[int, float]) -> dict[str, float]:
    """The transfer columns of the module docstring, from one run's validation scores and choice and its
    held-out scores (``{iteration: score}``, as :func:`~torchrl_suas.evaluation.selection.read_selection`
    gives them)."""
    from scipy.stats import spearmanr

    if sorted(validation) != sorted(held_out):
        raise ValueError(f"validation has iterations {sorted(validation)}, held-out {sorted(held_out)}")
    its = sorted(validation)
    rho = float(spearmanr([validation[i] for i in its], [held_out[i] for i in its])[0])
    return {"candidates": float(len(its)), "rho": rho, "chosen": held_out[chosen], "last": held_out[its[-1]],
            "random": float(np.mean(list(held_out.values()))), "oracle": min(held_out.values())}


def cell(key: str, value) -> str:
    """A table cell: the run's label, a count, or a score to 3 decimals."""
    return value if key == "run" else f"{value:.0f}" if key in ("candidates", "episodes") else f"{value:.3f}"


def with_mean(table: list[dict]) -> list[dict]:
    """``table`` and a last row ``mean``: the mean of every column over the runs."""
    columns = [k for k in table[0] if k != "run"]
    return [*table, {"run": "mean", **{k: float(np.mean([row[k] for row in table])) for k in columns}}]


def attack_order(config: Path) -> list[str]:
    """The ``attacks`` entries of an ``evaluate`` run's ``config.yaml``, in order."""
    from omegaconf import OmegaConf

    attacks = OmegaConf.load(config).get("attacks")
    if not isinstance(attacks, (list, tuple)) and not OmegaConf.is_list(attacks):
        raise ValueError(f"{config}: attacks is {attacks!r}, not the list of a finished sweep")
    return [str(a) for a in attacks]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", help="label=<select_checkpoint.py --out folder>")
    parser.add_argument("--splits", type=int, default=200)
    parser.add_argument("--windows", nargs="+", type=int, default=[0, 1, 2])
    parser.add_argument("--max-delay", type=float, default=60.0)
    parser.add_argument("--seed", type=int, default=0, help="seed of the random splits")
    parser.add_argument("--held-out", nargs="*", default=[], metavar="LABEL=FOLDER",
                        help="select_checkpoint.py --out folders of the same runs on other traffic")
    parser.add_argument("--out", type=Path, help="also write the split-half table as CSV")
    args = parser.parse_args(argv)
    if args.splits < 1:
        print(f"--splits: {args.splits} (at least 1)", file=sys.stderr)
        return 2
    if any(w < 0 for w in args.windows):
        print(f"--windows: {args.windows} (each at least 0)", file=sys.stderr)
        return 2
    windows = sorted(set([0, *args.windows]))
    try:
        folders = selection_folders(args.runs, ("validation/episodes.csv", "validation/config.yaml"))
        held_out = selection_folders(args.held_out, ("selection.csv",))
        runs = [(label, read_episodes_csv(folder / "validation/episodes.csv"),
                 attack_order(folder / "validation/config.yaml")) for label, folder in folders]
    except ValueError as err:
        print(err, file=sys.stderr)
        return 2
    validation = dict(folders)
    for label, _ in held_out:
        if label not in validation:
            print(f"--held-out {label}=...: no run labelled {label!r}", file=sys.stderr)
            return 2
        if not (validation[label] / "selection.csv").is_file():
            print(f"{label}={validation[label]}: no selection.csv (needed by --held-out)", file=sys.stderr)
            return 2

    rng = np.random.default_rng(args.seed)
    table = []
    for label, rows, order in runs:
        try:
            table.append({"run": label, **study(rows, order, args.splits, windows, args.max_delay, rng)})
        except ValueError as err:
            print(f"{label}: {err}", file=sys.stderr)
            return 2
    table = with_mean(table)
    print(f"split-half study: {args.splits} random splits per run (seed {args.seed}); scores on the held-out half\n")
    print(rows_table(table, cell))
    if held_out:
        rows = []
        for label, folder in held_out:
            try:
                rows.append({"run": label, **transfer(*read_selection(validation[label]), read_selection(folder)[0])})
            except ValueError as err:
                print(f"--held-out {label}: {err}", file=sys.stderr)
                return 2
        print("\ntransfer: held-out scores of the validation choice\n")
        print(rows_table(with_mean(rows), cell))
    if args.out:
        write_csv(args.out, table)
    return 0



if __name__ == "__main__":
    sys.exit(main())
