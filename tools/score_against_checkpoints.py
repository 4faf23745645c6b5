"""Score a policy on a run's validation traffic against every checkpoint of that run.

    python tools/score_against_checkpoints.py --label wv_swa \\
        seed0=/work/runs/valswa/seed0,/work/runs/sel/wv-seed0  seed1=...

Each item is ``<name>=<sweep>,<selection>``: ``<sweep>`` is an ``evaluate`` run folder holding policy
``--label`` on the validation traffic, cells and suite of the ``tools/select_checkpoint.py --out``
folder ``<selection>`` (same ``eval_seed``, episodes, R, attacks and action modes, which is checked).
The score is the selection rule's (``torchrl_suas.evaluation.selection``): the mean over the cells of
the strongest attack's NMAC events per episode. Prints a markdown table, one row per item: the
policy's score, the run's last checkpoint's, the mean and the best over the run's checkpoints, the
checkpoint the rule chose, and the policy's rank among them; a row of means; then how many items
the policy beats the last checkpoint on. ``--attack NAME`` scores every policy under that one attack of the suite
instead of the strongest (from the sweeps' ``episodes.csv``). Bad input: one line naming the item or
file, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from statistics import mean

import yaml

from torchrl_suas.analysis.tables import read_episodes_csv, read_results_csv, strongest_rows
from torchrl_suas.evaluation.selection import candidate_label, read_selection, validation_scores

#: The sweep settings that must match for the scores to be compared on the same traffic.
SAME = ("eval_seed", "episodes", "corruption_probs", "attacks", "action_modes", "teacher")


def policy_score(strongest: list[dict], policy: str) -> float:
    """The selection rule's score of ``policy`` in a sweep's ``strongest.csv`` rows."""
    rows = [{**r, "policy": candidate_label(0)} for r in strongest if r["policy"] == policy]
    if not rows:
        raise ValueError(f"no rows of policy {policy!r}")
    return validation_scores(rows)[0]["score"]


def attack_rows(folder: Path, attack: str) -> list[dict]:
    """``strongest.csv`` rows of a suite of the one ``attack``, from the sweep's ``episodes.csv``."""
    path = folder / "episodes.csv"
    if not path.is_file():
        raise ValueError(f"no {path}")
    rows = [r for r in read_episodes_csv(path) if r["attack"] == attack]
    if not rows:
        raise ValueError(f"{path}: no rows of attack {attack!r}")
    return strongest_rows(rows, [attack])[0]


def compare(name: str, sweep: Path, selection: Path, label: str, attack: str | None = None) -> dict:
    """One row of the table (raises ValueError naming the file or setting that does not fit)."""
    for path in (sweep / "strongest.csv", sweep / "config.yaml", selection / "selection.csv",
                 selection / "validation" / "config.yaml"):
        if not path.is_file():
            raise ValueError(f"{name}: no {path}")
    ours = yaml.safe_load((sweep / "config.yaml").read_text())
    theirs = yaml.safe_load((selection / "validation" / "config.yaml").read_text())
    for key in SAME:
        if ours.get(key) != theirs.get(key):
            raise ValueError(f"{name}: {key} is {ours.get(key)!r} in {sweep}, {theirs.get(key)!r} in {selection}")
    scores, chosen = read_selection(selection)
    if attack is None:
        score = policy_score(read_results_csv(sweep / "strongest.csv"), label)
    else:
        score = policy_score(attack_rows(sweep, attack), label)
        scores = {row["iteration"]: row["score"]
                  for row in validation_scores(attack_rows(selection / "validation", attack))}
    return {"name": name, "score": score, "last": scores[max(scores)], "mean": mean(scores.values()),
            "best": min(scores.values()), "chosen": scores[chosen],
            "rank": 1 + sum(v < score for v in scores.values()), "of": len(scores) + 1}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--label", required=True, help="the policy's label in the sweeps")
    parser.add_argument("--attack", help="score under this attack of the suite instead of the strongest")
    parser.add_argument("items", nargs="+", metavar="NAME=SWEEP,SELECTION")
    args = parser.parse_args(argv)
    rows = []
    for item in args.items:
        name, _, folders = item.partition("=")
        sweep, _, selection = folders.partition(",")
        try:
            if not name or not sweep or not selection:
                raise ValueError(f"{item}: expected NAME=SWEEP,SELECTION")
            rows.append(compare(name, Path(sweep), Path(selection), args.label, args.attack))
        except ValueError as err:
            print(err, file=sys.stderr)
            return 2
    print(f"| run | {args.label} | last checkpoint | mean checkpoint | best checkpoint | chosen | rank |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['name']} | {r['score']:.2f} | {r['last']:.2f} | {r['mean']:.2f} | {r['best']:.2f} | "
              f"{r['chosen']:.2f} | {r['rank']} of {r['of']} |")
    means = {k: mean(r[k] for r in rows) for k in ("score", "last", "mean", "best", "chosen")}
    print(f"| mean | {means['score']:.2f} | {means['last']:.2f} | {means['mean']:.2f} | {means['best']:.2f} | "
          f"{means['chosen']:.2f} | |")
    better = sum(r["score"] < r["last"] for r in rows)
    scored = f"{args.attack}'s" if args.attack else "the strongest attack's"
    print(f"\nscore: mean of {scored} NMAC events/episode over the validation cells; {args.label} is below the "
          f"last checkpoint in {better} of {len(rows)} runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
