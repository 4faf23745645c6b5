#!/bin/bash
# Issue 13: the preset tuned_warm_d005_sel end to end on four held-out training seeds (10-13), by the one
# command a user runs: reproduce trains the tuned teacher, the warm-started robust stage and its neither control
# with the delay term, selects each phase-2 run's checkpoint on validation traffic (eval seed 70000 + 1000 k) and
# sweeps the chosen ones under the issue's protocol (the strongest-attack suite, greedy and sampled, R in SUITE_GRID,
# 50 episodes per R as on seeds 5-9, eval seed 20000 + 1000 k). Code 08faabd (frozen in a worktree), one run after
# another, two workers, nice 19, on the 2-core machine beside the session's other work.
#
# Stated before any test sweep of these seeds finished (seed 10's validation tables had been read): seeds 0-9 pooled give the selected neither control (the
# best-evidenced procedure) an IQM ratio of 0.37 / 0.43 (greedy / sampled) and the selected stage with the KL terms
# 0.44 / 0.46, with P(stage < control) 0.41 / 0.46 at R = 0.95. Five held-out seeds are a replication of the same
# size as the five-seed studies (a sign-flip test over five seeds has p >= 0.0625): they test whether those ten-seed
# estimates hold when the procedure is rerun by the library's pipeline instead of the tools, and they join the pooled
# rows (fifteen seeds). Seeds 10-12 were started first; 13 and 14 were added once the first seed's run suggested
# about 20 min per seed (an under-estimate: 28-35 min were measured), before any of their results. Seed 14 was then stopped before it started, unseen:
# at the time per seed measured on seeds 11 and 12 (28-40 min beside the session's other work) it would have ended
# too late in the session to be analysed. So four held-out seeds (a sign-flip test over four has p >= 0.125), and
# fourteen pooled.
for K in 10 11 12 13; do
  torchrl-suas reproduce preset=tuned_warm_d005_sel "seeds=[$K]" suite=strongest episodes=50 workers=2 \
    progress=false run_dir=wds-seed$K
done
# Shipped from each run (tools/ship_policy.py; /work/runs/ship.sh of the session): nominal_tuned_seed<K> (its
# seed<K>/nominal/checkpoints/final.pt), robust_warm_d005_sel_tuned_seed<K> and neither_warm_d005_sel_tuned_seed<K>
# (the checkpoints that seed<K>/select_{robust,neither}/selection.csv marks chosen).
#
# Copied here per seed: seed<K>/eval/ (config.yaml, episodes.csv, summary.csv, strongest.csv),
# seed<K>/select_<name>/ (selection.csv, selection.md, validation/{config.yaml,episodes.csv,summary.csv,strongest.csv})
# and seed<K>/report.md (the run's report: stage wall-clocks and commands). In the copies of the test sweeps the
# labels robust and neither are renamed warm_d005_sel and neither_warm_d005_sel, the names of the same procedure's
# sweeps on seeds 0-9, so that the pooled commands below can join them (nothing else is changed):
for K in 10 11 12 13; do
  mkdir -p seed$K/eval && for f in config.yaml episodes.csv summary.csv strongest.csv; do
    cp wds-seed$K/seed$K/eval/$f seed$K/eval/; done
  python - seed$K/eval <<'PY'
import csv, sys
from pathlib import Path
folder, names = Path(sys.argv[1]), {"robust": "warm_d005_sel", "neither": "neither_warm_d005_sel"}
for name in ("episodes.csv", "summary.csv", "strongest.csv"):
    rows = list(csv.DictReader(open(folder / name, newline="")))
    for row in rows:
        row["policy"] = names.get(row["policy"], row["policy"])
    with open(folder / name, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
config = (folder / "config.yaml").read_text()
(folder / "config.yaml").write_text(config.replace("- robust\n", "- warm_d005_sel\n").replace("- neither\n", "- neither_warm_d005_sel\n"))
PY
done

D=docs/results
# 1. the four held-out seeds alone: the stage and its control against their teachers and each other
python tools/headline.py $D/tuned-warm-d005-sel-seeds10-13 --robust neither_warm_d005_sel --vs warm_d005_sel --per-seed --power 1
python tools/headline.py $D/tuned-warm-d005-sel-seeds10-13 --robust warm_d005_sel --vs neither_warm_d005_sel --per-seed --power 1
# 2. fourteen seeds, the first 50 episodes of every cell: the scoreboard rows
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005_sel neither_warm_d005_sel
# 3. seed by seed, the KL-term test over fourteen seeds
python tools/pooled_pairs.py --pair warm_d005_sel=$D/robust-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9,$D/tuned-warm-d005-sel-seeds10-13 \
  neither_warm_d005_sel=$D/neither-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9,$D/tuned-warm-d005-sel-seeds10-13
