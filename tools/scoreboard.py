"""One row per evaluated procedure: issue 13's criteria side by side, from the committed sweeps.

    python tools/scoreboard.py docs/results/scoreboard.yaml [--only POLICY ...]

The YAML lists the procedures, each as the ``tools/headline.py`` pool that its report section uses::

    stages:
      - policy: warm_d005_sel            # the label of its sweeps
        control: neither_warm_d005_sel   # its matched control without the KL terms (optional)
        seeds: [tuned-strongest-100]     # folders whose training seeds are pooled (headline's FOLDER ...)
        add: [robust-warm-d005-sel-strongest-100, neither-warm-d005-sel-strongest-100]   # headline's --add
        episodes: 50                     # optional: the first N episodes of every cell (headline's --episodes)
        note: selected on validation traffic

Folders are relative to the YAML file. Each row pools the training seeds as ``headline.py`` does
(nested bootstrap over training seeds, then episodes) and prints: the seeds and episodes per cell;
the mean NMAC events per episode at R = 0.95 under the strongest attack, greedy / sampled; the IQM
ratio to nominal there with its 95% CI (target 1/3); how many of the six low-R cells (R = 0, 0.15,
0.35, both modes) meet IQM <= 0.1 with upper CI <= 0.2; P(fewer NMAC events than the control) at R =
0.5 and 0.95 (target 0.75); P(fewer than nominal) at R = 0.95; the mean delay per completed flight
at R = 0 and the completed flights against no control (n/a when ``episodes`` cuts the sweeps: the
fractions are over whole sweeps); and the R at which greedy and sampled means lie within each
other's CI. ``--only`` prints the rows of those policies. Bad input: one line naming the file or key,
exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import yaml
from headline import _f, _interval, _pooled, targets

from torchrl_suas.analysis.tables import ratios

KEYS = {"policy", "control", "seeds", "add", "episodes", "note"}
HEADER = ("| policy | note | seeds | episodes per cell | NMAC/episode at R = 0.95, greedy / sampled "
          "| IQM ratio to nominal at R = 0.95, greedy / sampled [CI] (target 1/3) | low-R cells met (of 6) "
          "| control | P(< control) at R = 0.5, greedy / sampled | P(< control) at R = 0.95 "
          "| P(< nominal) at R = 0.95 | delay at R = 0, greedy / sampled (s) | completed / no control at R = 0 "
          "| greedy and sampled agree at R |")


def _fail(message: str) -> None:
    print(f"scoreboard.py: {message}", file=sys.stderr)
    sys.exit(2)


def read_stages(path: Path) -> list[dict]:
    """The ``stages`` of ``path``, with folders resolved against its folder; exit 2 naming the key."""
    if not path.is_file():
        _fail(f"{path}: no such file")
    stages = (yaml.safe_load(path.read_text()) or {}).get("stages")
    if not isinstance(stages, list) or not stages:
        _fail(f"{path}: 'stages' must be a non-empty list")
    out = []
    for i, stage in enumerate(stages):
        where = f"{path}: stages[{i}]"
        if not isinstance(stage, dict) or not isinstance(stage.get("policy"), str):
            _fail(f"{where}: needs a 'policy' label")
        if set(stage) - KEYS:
            _fail(f"{where}: unknown key(s) {sorted(set(stage) - KEYS)} (known: {sorted(KEYS)})")
        folders = {}
        for key in ("seeds", "add"):
            names = stage.get(key, [] if key == "add" else None)
            if not isinstance(names, list) or (key == "seeds" and not names):
                _fail(f"{where}.{key}: expected a {'non-empty ' if key == 'seeds' else ''}list of folders")
            folders[key] = [path.parent / name for name in names]
            for folder in folders[key]:
                if not folder.is_dir():
                    _fail(f"{where}.{key}: {folder} is not a folder")
        episodes = stage.get("episodes")
        if episodes is not None and not (isinstance(episodes, int) and episodes > 0):
            _fail(f"{where}.episodes: {episodes!r} (expected a number of episodes > 0)")
        out.append({**stage, **folders, "episodes": episodes})
    return out


def stage_row(stage: dict) -> str:
    """The scoreboard row of one stage (:func:`read_stages`)."""
    policy, control = stage["policy"], stage.get("control")
    references = ("nominal",) + ((control,) if control else ())
    folders, pooled = [stage["seeds"][0], *stage["add"]], stage["seeds"][1:]
    cells, better, strongest = _pooled(folders, policy, references, None, pooled, stage["episodes"])
    if not any(k[0] == policy for k in cells):
        _fail(f"stage {policy}: no sweep of policy {policy!r} in {', '.join(map(str, folders + pooled))}")
    if control and not any(k[0] == control for k in cells):
        _fail(f"stage {policy}: no sweep of its control {control!r} for the same seeds")
    rs = sorted({r for (_, r, _) in cells})
    found = targets(cells, better, policy, rs, control=control or "")
    ratio = {x["action_mode"]: x for x in ratios([e for e in strongest if float(e["R"]) == 0.95]) if x["policy"] == policy}
    seeds = sorted({int(e["train_seed"]) for e in strongest if e["policy"] == policy})
    n_episodes = stage["episodes"] or max(int(e["episode"]) for e in strongest if e["policy"] == policy) + 1

    def modes(fmt, get):  # "greedy / sampled" of get(mode), n/a where it is missing
        return " / ".join("n/a" if (x := get(mode)) is None else fmt(x) for mode in ("greedy", "sampled"))

    low = [t for t in found if t["kind"] == "low_r"]
    agree = [f"{t['R']:g}" for t in found if t["kind"] == "decisive" and t["met"]]
    columns = [
        policy, stage.get("note", ""), f"{len(seeds)} ({seeds[0]}-{seeds[-1]})", str(n_episodes),
        modes(lambda c: _f(c["nmac_events_mean"]), lambda m: cells.get((policy, 0.95, m))),
        modes(lambda x: _interval(x, "ratio"), ratio.get),
        f"{sum(bool(t['met']) for t in low)}" + ("" if len(low) == 6 else f" of {len(low)} found"),
        control or "-",
        *(modes(lambda x: _interval(x, "p"), lambda m, r=r: better.get((control, r, m))) if control else "-"
          for r in (0.5, 0.95)),
        modes(lambda x: _interval(x, "p"), lambda m: better.get(("nominal", 0.95, m))),
        modes(lambda c: _f(c["mean_delay_mean"], 0), lambda m: cells.get((policy, 0.0, m))),
        modes(lambda c: _f(c["completed_fraction"]), lambda m: cells.get((policy, 0.0, m))),
        ", ".join(agree) or "none",
    ]
    return "| " + " | ".join(columns) + " |"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("spec", type=Path, help="the YAML list of stages")
    parser.add_argument("--only", nargs="+", metavar="POLICY", help="print only these policies' rows")
    args = parser.parse_args(argv)
    stages = read_stages(args.spec)
    if args.only:
        unknown = set(args.only) - {s["policy"] for s in stages}
        if unknown:
            _fail(f"--only: {sorted(unknown)} not in {args.spec}")
        stages = [s for s in stages if s["policy"] in args.only]
    print(HEADER)
    print("|" + "---|" * HEADER.count(" | ") + "---|")
    for stage in stages:
        print(stage_row(stage), flush=True)


if __name__ == "__main__":
    main()
