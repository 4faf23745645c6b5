"""Pool matched pairs of procedures: the mean difference of per-seed NMAC under the strongest attack.

    python tools/pooled_pairs.py --pair LABEL=FOLDER[@ITS_LABEL][,...] LABEL=FOLDER[@ITS_LABEL][,...] [--pair ...] [--reps 2000] [--flips 200000] [--leave-one-out R]
        [--interaction] [--checkpoints ITERATION [ITERATION ...] [--sweep validation] [--figure F]]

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
A folder whose sweeps name the procedure otherwise is ``FOLDER@ITS_LABEL`` (e.g. the same runs' last
checkpoints, labelled ``warm_d005_last`` in one folder and ``warm_d005`` in another); the tables keep
``LABEL``.

``--interaction`` (exactly two pairs) adds, per R and action mode, the difference of the two pairs'
differences seed by seed, ``(treated_1 - control_1) - (treated_2 - control_2)`` (e.g. the KL terms'
effect at twice the budget minus their effect at the usual one), with its 95% bootstrap CI over
training seeds and the sign-flip p over seeds (:func:`torchrl_suas.analysis.stats.pooled_difference`
of the two difference rows). Its null is "each seed's two differences are exchangeable": the treatment
changes the same at both settings, and a seed's two pairs have noise of the same spread.

``--checkpoints 20 50 final`` pools the checkpoint sweeps of ``tools/select_checkpoint.py`` instead, at
those training iterations (``final``: each run's last checkpoint): each folder is a set of
``seed<k>/`` whose ``--sweep`` folder (default ``validation``; ``heldout/validation`` for a
``select_checkpoint.py --out seed<k>/heldout`` sweep) holds one run's ``strongest.csv``, with one
``it<iteration>`` row per checkpoint and cell. That asks *when* in training the treatment helps.
``--figure F`` plots the pooled difference along the checkpoints with its CI, one panel per R.
Bad input: one line naming the argument or file, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from headline import check_same_traffic, seed_means

from torchrl_suas.analysis.stats import pooled_difference
from torchrl_suas.analysis.tables import read_results_csv
from torchrl_suas.evaluation.selection import candidate_iteration


def _fail(message: str) -> None:
    print(f"pooled_pairs.py: {message}", file=sys.stderr)
    sys.exit(2)


def _side(arg: str) -> tuple[str, list[tuple[Path, str]]]:
    """``LABEL=FOLDER[@ITS_LABEL][,...]`` -> ``(LABEL, [(folder, the label of its sweeps)])``."""
    label, sep, folders = arg.partition("=")
    entries = [f.rpartition("@")[::2] if "@" in f else (f, label) for f in folders.split(",") if f]
    if not sep or not label or not entries or not all(own for _, own in entries):
        _fail(f"--pair: {arg!r} is not LABEL=FOLDER[@ITS_LABEL][,FOLDER...]")
    for path, _ in entries:
        if not Path(path).is_dir():
            _fail(f"--pair: {path} is not a folder")
    return label, [(Path(path), own) for path, own in entries]


def per_seed_means(label: str, folders: list[tuple[Path, str]]) -> tuple[dict, dict]:
    """``({(seed, R, mode): mean NMAC events per episode}, {seed: its strongest.csv})`` of ``label``
    from ``folders``, :func:`_side`'s ``(folder, the label of its sweeps)`` entries
    (:func:`headline.seed_means` of each folder)."""
    means, files = {}, {}
    for folder, own in folders:
        for (policy, mode), by_r in seed_means([folder]).items():
            if policy != own:
                continue
            for r, by_seed in by_r.items():
                for seed, value in by_seed.items():
                    if (seed, r, mode) in means:
                        _fail(f"--pair: policy {label!r} has training seed {seed} in {files[seed].parents[2]} "
                              f"and in {folder}")
                    means[(seed, r, mode)] = value
                    files[seed] = folder / f"seed{seed}" / "eval" / "strongest.csv"
    if not means:
        _fail(f"--pair: no strongest.csv row of policy {label!r} under "
              + ", ".join(f"{folder}@{own}" for folder, own in folders))
    return means, files


def checkpoint_means(label: str, folders: list[Path], sweep: str, points: list[str]) -> tuple[dict, dict]:
    """``({(seed, point, R, mode): mean NMAC events per episode}, {seed: its strongest.csv})`` of the
    checkpoint sweeps ``<folder>/seed<k>/<sweep>/strongest.csv`` at the iterations ``points``
    (``"final"``: the sweep's last checkpoint)."""
    means, files = {}, {}
    for folder in folders:
        for path in sorted(folder.glob(f"seed*/{sweep}/strongest.csv")):
            seed = int(path.relative_to(folder).parts[0][4:])
            if seed in files:
                _fail(f"--pair: {label!r} has training seed {seed} in {files[seed]} and in {path}")
            by_iteration: dict[int, dict] = {}
            for row in read_results_csv(path):
                try:
                    iteration = candidate_iteration(row["policy"])
                except ValueError as err:
                    _fail(f"--checkpoints: {path}: {err} (not a select_checkpoint.py sweep)")
                by_iteration.setdefault(iteration, {})[(float(row["R"]), row["action_mode"])] = float(row["nmac_events"])
            iterations = sorted(by_iteration)
            for point in points:
                iteration = iterations[-1] if point == "final" else int(point)
                if iteration not in by_iteration:
                    _fail(f"--checkpoints: {path} has no checkpoint at iteration {point} (it has {iterations})")
                for (r, mode), value in by_iteration[iteration].items():
                    means[(seed, point, r, mode)] = value
            files[seed] = path
    if not means:
        _fail(f"--pair: no seed<k>/{sweep}/strongest.csv under {', '.join(map(str, folders))} ({label})")
    return means, files


def plot_checkpoints(pooled: dict, points: list[str], path: Path, title: str) -> None:
    """One panel per R: the pooled difference (treated - control) at each checkpoint with its 95% CI,
    greedy solid and sampled dashed (``pooled``: ``{(point, R, mode): pooled_difference(...)}``)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rs = sorted({r for _, r, _ in pooled})
    fig, axes = plt.subplots(1, len(rs), figsize=(5 * len(rs), 3.6), squeeze=False)
    for ax, r in zip(axes[0], rs):
        for mode, style, color in (("greedy", "-o", "C0"), ("sampled", "--s", "C1")):
            found = [(i, pooled[(p, r, mode)]) for i, p in enumerate(points) if (p, r, mode) in pooled]
            if not found:
                continue
            at = [i for i, _ in found]
            ax.plot(at, [c["mean"] for _, c in found], style, color=color, label=mode)
            ax.fill_between(at, [c["lo"] for _, c in found], [c["hi"] for _, c in found], color=color, alpha=0.15)
        ax.axhline(0.0, color="k", lw=0.8)
        ax.set_xticks(range(len(points)), points)
        ax.set_xlabel("checkpoint (PPO iteration)")
        ax.set_title(f"R = {r:g}: treated - control, NMAC/episode (95% CI)", fontsize=10)
        ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(f"wrote {path}", file=sys.stderr)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pair", nargs=2, action="append", required=True, metavar=("TREATED", "CONTROL"))
    parser.add_argument("--reps", type=int, default=2000, help="bootstrap replicates")
    parser.add_argument("--flips", type=int, default=200_000, help="random sign patterns of the sign-flip test")
    parser.add_argument("--leave-one-out", type=float, metavar="R",
                        help="also pool the pairs with each one left out, at this R")
    parser.add_argument("--interaction", action="store_true",
                        help="two pairs: also the first pair's difference minus the second's, seed by seed")
    parser.add_argument("--checkpoints", nargs="+", metavar="ITERATION",
                        help="pool checkpoint sweeps at these iterations ('final': each run's last)")
    parser.add_argument("--sweep", default="validation",
                        help="with --checkpoints: the folder of seed<k> that holds strongest.csv")
    parser.add_argument("--figure", type=Path, help="with --checkpoints: plot the pooled difference to this file")
    args = parser.parse_args(argv)
    if args.figure is not None and not args.checkpoints:
        _fail("--figure: needs --checkpoints")
    if args.interaction and len(args.pair) != 2:
        _fail(f"--interaction: needs exactly two --pair, got {len(args.pair)}")
    points = args.checkpoints or [None]
    for point in points:
        if point is not None and point != "final" and not point.isdigit():
            _fail(f"--checkpoints: {point!r} is not an iteration nor 'final'")

    def means_of(label, folders):
        if args.checkpoints:
            if any(own != label for _, own in folders):
                _fail(f"--pair {label}: FOLDER@ITS_LABEL names test sweeps' policies; --checkpoints sweeps have none")
            return checkpoint_means(label, [folder for folder, _ in folders], args.sweep, points)
        means, files = per_seed_means(label, folders)
        return {(s, None, r, m): v for (s, r, m), v in means.items()}, files

    pairs = []
    for treated, control in args.pair:
        (lt, ft), (lc, fc) = _side(treated), _side(control)
        (mt, pt), (mc, pc) = means_of(lt, ft), means_of(lc, fc)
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

    def matrices(chosen, point, r, mode):
        x = np.array([[mt[(s, point, r, mode)] for s in seeds] for _, _, mt, _ in chosen])
        y = np.array([[mc[(s, point, r, mode)] for s in seeds] for _, _, _, mc in chosen])
        return x, y

    grid = sorted({k[1:] for k in cells}, key=lambda c: (points.index(c[0]), c[1], c[2] != "greedy"))
    def lead(point, sep=" | "):  # the checkpoint column, absent for test sweeps (point None)
        return "" if point is None else f"{point}{sep}"

    columns = [(p, m) for p, r, m in grid if args.leave_one_out is not None and abs(r - args.leave_one_out) < 1e-9]
    if args.leave_one_out is not None and not columns:
        _fail(f"--leave-one-out: no cells at R = {args.leave_one_out:g} (the sweeps have R = "
              f"{sorted({c[1] for c in grid})})")
    sweeps = f"the checkpoint sweeps {args.sweep}/strongest.csv" if args.checkpoints else "the strongest attack"
    n_pairs = f"{len(pairs)} pair{'s' if len(pairs) > 1 else ''}"
    print(f"{n_pairs} x {len(seeds)} training seeds (seeds {seeds}); NMAC events per episode under "
          f"{sweeps}, treated - control; 95% crossed bootstrap over pairs and seeds\n")
    print(f"| {lead('checkpoint' if args.checkpoints else None)}R | mode | " + " | ".join(f"{lt} - {lc}" for lt, lc, _, _ in pairs)
          + " | pooled treated | pooled control | pooled difference [CI] | sign-flip p | cells lower |")
    print(f"|{'---|' if args.checkpoints else ''}---|---|" + "---|" * (len(pairs) + 5))
    pooled = {}
    for point, r, mode in grid:
        x, y = matrices(pairs, point, r, mode)
        res = pooled[(point, r, mode)] = pooled_difference(x, y, reps=args.reps, flips=args.flips)
        each = " | ".join(f"{d:+.2f}" for d in (x - y).mean(axis=1))
        print(f"| {lead(point)}{r:g} | {mode} | {each} | {res['x']:.2f} | {res['y']:.2f} | "
              f"{res['mean']:+.2f} [{res['lo']:+.2f}, {res['hi']:+.2f}] | {res['p']:.3f} | {res['lower']:.2f} |")
    if args.figure is not None:
        plot_checkpoints(pooled, points, args.figure, f"{n_pairs} x {len(seeds)} seeds, {args.sweep}")
    if args.interaction:
        (l1, c1, _, _), (l2, c2, _, _) = pairs
        print(f"\nInteraction, seed by seed: ({l1} - {c1}) - ({l2} - {c2}); 95% bootstrap over seeds\n")
        print(f"| {lead('checkpoint' if args.checkpoints else None)}R | mode | first difference | second difference "
              "| interaction [CI] | sign-flip p | seeds lower |")
        print(f"|{'---|' if args.checkpoints else ''}---|---|" + "---|" * 5)
        for point, r, mode in grid:
            x, y = matrices(pairs, point, r, mode)
            d = x - y
            res = pooled_difference(d[:1], d[1:], reps=args.reps, flips=args.flips)
            print(f"| {lead(point)}{r:g} | {mode} | {res['x']:+.2f} | {res['y']:+.2f} | "
                  f"{res['mean']:+.2f} [{res['lo']:+.2f}, {res['hi']:+.2f}] | {res['p']:.3f} | {res['lower']:.2f} |")
    if not columns or len(pairs) < 2:
        return
    r = args.leave_one_out
    print(f"\nLeaving each pair out at R = {r:g}: pooled difference [CI], sign-flip p\n")
    print("| pair left out | " + " | ".join(f"{lead(p, ' ')}{m}" for p, m in columns) + " |")
    print("|---|" + "---|" * len(columns))
    for i, (lt, lc, _, _) in enumerate(pairs):
        rest = pairs[:i] + pairs[i + 1:]
        out = [pooled_difference(*matrices(rest, p, r, m), reps=args.reps, flips=args.flips) for p, m in columns]
        print(f"| {lt} - {lc} | " + " | ".join(f"{o['mean']:+.2f} [{o['lo']:+.2f}, {o['hi']:+.2f}], {o['p']:.3f}"
                                                for o in out) + " |")


if __name__ == "__main__":
    main()
