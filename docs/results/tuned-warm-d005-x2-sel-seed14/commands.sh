#!/bin/bash
# Issue 13: the preset tuned_warm_d005_x2_sel end to end on a fifteenth training seed (14), by the one command a
# user runs: reproduce trains the tuned teacher, the warm-started robust stage and its neither control at twice the
# budget (4e6 agent-transitions) with the delay term, selects each phase-2 run's checkpoint on validation traffic
# (eval seed 70000 + 1000 k) and sweeps the chosen ones under the protocol (the strongest-attack suite,
# greedy and sampled, R in SUITE_GRID, 50 episodes per R as on seeds 5-13, eval seed 20000 + 1000 k). Code 3077802
# (frozen in a worktree), two workers, nice 19, on the 2-core machine beside the session's other work.
#
# Written before the run started. Seed 14 was used by no earlier study. Questions:
#   (1) does the preset run end to end from an empty folder, and choose, train and select as its shipped runs were
#       (tests/test_reproduce.py checks the configs; this checks the pipeline)? Its stage wall-clocks are in report.md;
#   (2) seed 14 joins the fourteen-seed pools of the 2x pair (first 50 episodes per cell): the IQM ratio to the
#       teachers and the KL-term test (P(stage < control), seed by seed) on fifteen seeds. One seed alone is read for
#       direction only. Seed 14 has no 1x pair, so the budget and interaction tests stay on fourteen seeds.
torchrl-suas reproduce preset=tuned_warm_d005_x2_sel "seeds=[14]" suite=strongest episodes=50 workers=2 \
  progress=false run_dir=wx2p-seed14
# Shipped (tools/ship_policy.py): nominal_tuned_seed14 (seed14/nominal/checkpoints/final.pt),
# robust_warm_d005_x2_sel_tuned_seed14 and neither_warm_d005_x2_sel_tuned_seed14 (the checkpoints that
# seed14/select_{robust,neither}/selection.csv marks chosen).
#
# Copied here: seed14/eval/ (config.yaml, episodes.csv, summary.csv, strongest.csv), seed14/select_<name>/
# (selection.csv, selection.md, validation/{config.yaml,episodes.csv,summary.csv,strongest.csv}) and seed14/report.md.
# In the copies of the test sweep the labels robust and neither are renamed warm_d005_x2_sel and
# neither_warm_d005_x2_sel (the names of the same procedure's sweeps on seeds 0-13), as in
# docs/results/tuned-warm-d005-sel-seeds10-13/commands.sh; nothing else is changed.

D=docs/results
X04W=$D/warm-d005-x2-sel-seeds0-4; X04N=$D/neither-warm-d005-x2-sel-seeds0-4; X59=$D/warm-d005-x2-sel-seeds5-9
X1013=$D/warm-d005-x2-sel-seeds10-13; T1013=$D/tuned-warm-d005-sel-seeds10-13; S14=$D/tuned-warm-d005-x2-sel-seed14
# (2) seed 14 alone (direction only)
python tools/headline.py $S14 --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel --per-seed --power 1
# (2) fifteen seeds pooled, the first 50 episodes of each cell
python tools/headline.py $D/tuned-strongest-100 $D/tuned-seeds5-9 $T1013 $S14 --add $X04W --add $X04N --add $X59 \
  --add $X1013 --episodes 50 --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel --power 1
# (2) seed by seed, fifteen seeds (each seed's whole sweep): the KL-term test, and the stage against its teachers
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59,$X1013,$S14 \
  neither_warm_d005_x2_sel=$X04N,$X59,$X1013,$S14
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59,$X1013,$S14 \
  nominal=$D/tuned-strongest-100,$D/tuned-seeds5-9,$T1013,$S14
