"""Pool matched pairs of procedures: the mean difference of per-seed NMAC under the strongest attack.

    python tools/pooled_pairs.py --pair LABEL=FOLDER[,FOLDER...] LABEL=FOLDER[,FOLDER...] [--pair ...] [--reps 2000] [--flips 200000] [--leave-one-out R]

Each ``--pair`` names a treated and a control procedure (e.g. a phase-2 stage and its control
without the KL terms), each by its policy label and the folders whose ``seed<k>/eval/strongest.csv``
hold its sweeps (the ``nmac_events`` column: a training seed's mean NMAC events per episode under its
strongest attack, as ``headline.py --per-seed`` prints). Every pair must cover the same training
seeds, and each seed's two sweeps the same traffic (``headline.check_same_traffic``: the keys of
``headline.SAME_TRAFFIC`` in each sweep's ``config.yaml``). Prints, per R and action mode, each
pair's mean difference and the pooled one, with the 95% CI of the crossed bootstrap over pairs and training seeds and the p-value
of the sign-flip test (:func:`torchrl_suas.analysis.stats.pooled_difference`), and the share of
(pair, seed) cells in which the treated procedure had fewer NMACs. ``--leave-one-out R`` adds the
pooled difference at ``R`` with each pair left out in turn: whether one pair carries the result.
Five seeds of one pair detect only large differences (``report-tuned.md``, "What five seeds can
tell apart"); pooling asks whether the treatment helps on average over the procedures tried.
Bad input: one line naming the argument or file, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from headline import check_same_traffic, seed_means

from torchrl_suas.analysis.stats import pooled_difference


def _fail(message: str) -> None:
    print(f"pooled_pairs.py: {message}", file=sys.stderr)
    sys.exit(2)


def _side(arg: str) -> tuple[str, list[Path]]:
    label, sep, folders = arg.partition("=")
    paths = [Path(f) for f in folders.split(",") if f]
    if not sep or not label or not paths:
        _fail(f"--pair: {arg!r} is not LABEL=FOLDER[,FOLDER...]")
    for path in paths:
        if not path.is_dir():
            _fail(f"--pair: {path} is not a folder")
    return label, paths


def per_seed_means(label: str, folders: list[Path]) -> tuple[dict, dict]:
    """``({(seed, R, mode): mean NMAC events per episode}, {seed: its strongest.csv})`` of ``label``
    in ``folders`` (:func:`headline.seed_means` of each folder)."""
    means, files = {}, {}
    for folder in folders:
        for (policy, mode), by_r in seed_means([folder]).items():
            if policy != label:
                continue
            for r, by_seed in by_r.items():
                for seed, value in by_seed.items():
                    if (seed, r, mode) in means:
                        _fail(f"--pair: policy {label!r} has training seed {seed} in {files[seed].parents[2]} "
                              f"and in {folder}")
                    means[(seed, r, mode)] = value
                    files[seed] = folder / f"seed{seed}" / "eval" / "strongest.csv"
    if not means:
        _fail(f"--pair: no strongest.csv row of policy {label!r} under {', '.join(map(str, folders))}")
    return means, files


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pair", nargs=2, action="append", required=True, metavar=("TREATED", "CONTROL"))
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap replicates")
    parser.add_argument("--flips", type=int, default=200_000, help="random sign patterns of the sign-flip test")
    parser.add_argument("--leave-one-out", type=float, metavar="R",
                        help="also pool the pairs with each one left out, at this R")
    args = parser.parse_args(argv)
    pairs = []
    for treated, control in args.pair:
        (lt, ft), (lc, fc) = _side(treated), _side(control)
        (mt, pt), (mc, pc) = per_seed_means(lt, ft), per_seed_means(lc, fc)
        if set(mt) != set(mc):
            _fail(f"--pair {lt} {lc}: the cells differ ({lt}: seeds {sorted(pt)}, {lc}: seeds {sorted(pc)}); "
                  "both must cover the same seeds, R and modes")
        for seed in pt:
            check_same_traffic([pt[seed], pc[seed]])
        pairs.append((lt, lc, mt, mc))
    cells = set(pairs[0][2])
    for lt, lc, mt, _ in pairs[1:]:
        if set(mt) != cells:
            _fail(f"--pair {lt} {lc}: other seeds, R or modes than the first pair ({pairs[0][0]} {pairs[0][1]})")
    seeds = sorted({k[0] for k in cells})

    def matrices(chosen, r, mode):
        x = np.array([[mt[(s, r, mode)] for s in seeds] for _, _, mt, _ in chosen])
        y = np.array([[mc[(s, r, mode)] for s in seeds] for _, _, _, mc in chosen])
        return x, y

    grid = sorted({k[1:] for k in cells}, key=lambda c: (c[0], c[1] != "greedy"))
    modes = [m for r, m in grid if args.leave_one_out is not None and abs(r - args.leave_one_out) < 1e-9]
    if args.leave_one_out is not None and not modes:
        _fail(f"--leave-one-out: no cells at R = {args.leave_one_out:g} (the sweeps have R = "
              f"{sorted({c[0] for c in grid})})")
    print(f"{len(pairs)} pairs x {len(seeds)} training seeds (seeds {seeds}); NMAC events per episode under "
          "the strongest attack, treated - control; 95% crossed bootstrap over pairs and seeds\n")
    print("| R | mode | " + " | ".join(f"{lt} - {lc}" for lt, lc, _, _ in pairs)
          + " | pooled treated | pooled control | pooled difference [CI] | sign-flip p | cells lower |")
    print("|---|---|" + "---|" * (len(pairs) + 5))
    for r, mode in grid:
        x, y = matrices(pairs, r, mode)
        res = pooled_difference(x, y, reps=args.reps, flips=args.flips)
        each = " | ".join(f"{d:+.2f}" for d in (x - y).mean(axis=1))
        print(f"| {r:g} | {mode} | {each} | {res['x']:.2f} | {res['y']:.2f} | "
              f"{res['mean']:+.2f} [{res['lo']:+.2f}, {res['hi']:+.2f}] | {res['p']:.3f} | {res['lower']:.2f} |")
    if not modes or len(pairs) < 2:
        return
    r = args.leave_one_out
    print(f"\nLeaving each pair out at R = {r:g}: pooled difference [CI], sign-flip p\n")
    print("| pair left out | " + " | ".join(modes) + " |")
    print("|---|" + "---|" * len(modes))
    for i, (lt, lc, _, _) in enumerate(pairs):
        rest = pairs[:i] + pairs[i + 1:]
        out = [pooled_difference(*matrices(rest, r, mode), reps=args.reps, flips=args.flips) for mode in modes]
        print(f"| {lt} - {lc} | " + " | ".join(f"{o['mean']:+.2f} [{o['lo']:+.2f}, {o['hi']:+.2f}], {o['p']:.3f}"
                                                for o in out) + " |")


if __name__ == "__main__":
    main()
