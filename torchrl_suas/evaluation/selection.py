"""Checkpoint selection on validation traffic: the safest checkpoint of one training run.

A run's last iterate is one point of a trajectory whose safety under attack changes from checkpoint
to checkpoint (``docs/training-dynamics.md``). :func:`select` picks, among a run's periodic
checkpoints and its final one (:func:`~torchrl_suas.io.checkpoint.run_checkpoints`), the one with
the fewest NMAC events under the strongest attack on *validation* traffic: an ``eval_seed`` whose
airspaces the test sweep never meets, so that the test sweep of the chosen checkpoint stays an
unbiased estimate of its safety. ``reproduce``'s selection stage
(:func:`torchrl_suas.experiments.pipeline.selection_stage`, also ``tools/select_checkpoint.py``)
runs the validation sweep (the ``evaluate`` recipe over the run's checkpoints) and applies the
rule; ``tools/selection_reliability.py`` measures how far its choice holds on held-out episodes.

The rule, on the sweep's ``strongest.csv`` rows (one per candidate, R and action mode; candidates
labelled ``it<iteration>``):

1. score(c) = mean over the validation cells (R, action mode) of the strongest attack's mean NMAC
   events per episode;
2. c is *eligible* if its mean delay per completed flight at the smallest validation R is at most
   ``max_delay`` seconds in every action mode (the efficiency target of issue 13: 60 s). If no
   candidate is eligible, every candidate is, and the result says so (``fallback``);
3. the eligible candidate with the lowest score wins; ties go to the later iteration.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Sequence

from torchrl_suas.analysis.tables import write_csv

__all__ = ["candidate_label", "candidate_iteration", "validation_scores", "select",
           "selection_table", "write_selection", "selection_folders", "read_selection"]


def candidate_label(iteration: int) -> str:
    """The ``labels=`` entry of the checkpoint written at ``iteration`` in a validation sweep."""
    return f"it{iteration}"


def candidate_iteration(label: str) -> int:
    """Inverse of :func:`candidate_label`."""
    if not (label.startswith("it") and label[2:].isdigit()):
        raise ValueError(f"{label!r} is not a candidate label it<iteration>")
    return int(label[2:])


def validation_scores(strongest: Sequence[dict]) -> list[dict]:
    """One row per candidate, in iteration order: ``iteration``, ``score`` (step 1),
    ``nmac/<mode>/R=<R>`` for every cell, ``delay/<mode>`` at the smallest R and ``cells``.

    Every candidate must have the same cells (a sweep with missing cells is refused)."""
    by_candidate: dict[int, dict[tuple[float, str], dict]] = {}
    for row in strongest:
        cell = (float(row["R"]), str(row["action_mode"]))
        by_candidate.setdefault(candidate_iteration(str(row["policy"])), {})[cell] = row
    if not by_candidate:
        raise ValueError("no validation rows")
    cells = sorted(next(iter(by_candidate.values())))
    r_min = cells[0][0]
    out = []
    for iteration in sorted(by_candidate):
        rows = by_candidate[iteration]
        if sorted(rows) != cells:
            raise ValueError(f"candidate {candidate_label(iteration)} has cells {sorted(rows)}, the others {cells}")
        entry = {"iteration": iteration, "cells": len(cells),
                 "score": sum(float(rows[c]["nmac_events"]) for c in cells) / len(cells)}
        for r, mode in cells:
            entry[f"nmac/{mode}/R={r:g}"] = float(rows[(r, mode)]["nmac_events"])
            if r == r_min:
                entry[f"delay/{mode}"] = float(rows[(r, mode)]["mean_delay"])
        out.append(entry)
    return out


def select(scores: Sequence[dict], max_delay: float = 60.0) -> tuple[dict, bool]:
    """``(the chosen row of validation_scores, fallback)``: the rule of the module docstring.

    A NaN delay (no completed flight at the smallest R) is not eligible."""
    if not scores:
        raise ValueError("no candidates")

    def efficient(row: dict) -> bool:
        delays = [v for k, v in row.items() if k.startswith("delay/")]
        return all(not math.isnan(d) and d <= max_delay for d in delays)

    eligible = [row for row in scores if efficient(row)]
    fallback = not eligible
    pool = list(scores) if fallback else eligible
    return min(pool, key=lambda row: (row["score"], -row["iteration"])), fallback


def selection_table(scores: Sequence[dict], chosen: dict, fallback: bool, max_delay: float) -> str:
    """The Markdown table of :func:`validation_scores` rows, the ``chosen`` one marked, and the rule's note."""
    cells = [k for k in scores[0] if k.startswith(("nmac/", "delay/"))]
    lines = ["| iteration | score | " + " | ".join(cells) + " | chosen |", "|---|---|" + "---|" * (len(cells) + 1)]
    for row in scores:
        mark = "**yes**" if row["iteration"] == chosen["iteration"] else ""
        lines.append(f"| {row['iteration']} | {row['score']:.3f} | " + " | ".join(f"{row[c]:.2f}" for c in cells)
                     + f" | {mark} |")
    note = (f"no candidate had a mean delay <= {max_delay:g} s at the smallest R in every mode: chosen among all"
            if fallback else f"eligible: mean delay <= {max_delay:g} s at the smallest R in every mode")
    return "\n".join(lines) + f"\n\nscore: mean over the cells of the strongest attack's NMAC events/episode; {note}\n"


def write_selection(out: Path, run: str | Path, eval_seed: int, found: Sequence[tuple[int, Path]],
                    strongest: Sequence[dict], max_delay: float = 60.0) -> tuple[dict, bool]:
    """Apply the rule to the validation sweep ``strongest`` (its ``strongest.csv`` rows) of the
    checkpoints ``found`` of run folder ``run``; write ``<out>/selection.csv`` (one row per candidate,
    ``chosen`` marks the choice, ``path`` its checkpoint) and ``<out>/selection.md``.

    Returns ``(the chosen row, fallback)``; the chosen row's ``path`` is its checkpoint. A
    sweep whose candidates are not the iterations ``found`` is a ValueError."""
    scores = validation_scores(strongest)
    if [row["iteration"] for row in scores] != [i for i, _ in found]:
        raise ValueError(f"the validation sweep evaluated iterations {[row['iteration'] for row in scores]}, the run "
                         f"{run} has {[i for i, _ in found]}")
    chosen, fallback = select(scores, max_delay)
    paths = dict(found)
    for row in scores:
        row.update(chosen=int(row is chosen), path=str(paths[row["iteration"]]))
    out = Path(out)
    write_csv(out / "selection.csv", scores)
    (out / "selection.md").write_text(f"run: {run}\neval_seed: {eval_seed}\n\n"
                                      f"{selection_table(scores, chosen, fallback, max_delay)}")
    return chosen, fallback


def selection_folders(items: Sequence[str], required: Sequence[str]) -> list[tuple[str, Path]]:
    """``[(label, folder), ...]`` of command-line items ``label=<select_checkpoint.py --out folder>``.

    Raises ValueError naming the first item that lacks a label, a folder or one of the files
    ``required`` (paths relative to the folder)."""
    out = []
    for item in items:
        label, _, folder = item.partition("=")
        for name in required:
            if not label or not folder or not Path(folder, name).is_file():
                raise ValueError(f"{item}: no {name} (label=<select_checkpoint.py --out folder>)")
        out.append((label, Path(folder)))
    return out


def read_selection(folder: Path) -> tuple[dict[int, float], int]:
    """``({iteration: score}, the chosen iteration)`` of ``<folder>/selection.csv``, the table that
    ``tools/select_checkpoint.py`` writes. Raises ValueError if no row is marked ``chosen``."""
    path = Path(folder) / "selection.csv"
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    chosen = [int(r["iteration"]) for r in rows if r["chosen"] == "1"]
    if not chosen:
        raise ValueError(f"{path}: no row is marked chosen")
    return {int(r["iteration"]): float(r["score"]) for r in rows}, chosen[0]
