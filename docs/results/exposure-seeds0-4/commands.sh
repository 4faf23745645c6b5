#!/bin/bash
# Issue 13: how much of the robust stages' gain over their teachers at R = 0.95 is exposure. The warm-start stages fly
# faster than their teachers, so each aircraft spends less time in the air on the same traffic. The env counts
# airborne aircraft-hours (episode metric flight_hours, fb42b44); the committed sweeps predate it, so the teachers,
# the tuned preset's robust stage and the selected warm-start pair are evaluated again at R = 0.95, 32 episodes per
# cell (other airspaces than the test sweeps': a sweep's traffic depends on its size; all four policies of a seed
# meet the same ones). Code fb42b44, one thread, beside other jobs. Written before the results:
#   question: is the IQM ratio to the teachers of NMAC events per flight hour higher than that of NMAC events per
#   episode, and by how much?
for K in 0 1 2 3 4; do
  S=_seed$K; [ $K = 0 ] && S=
  torchrl-suas evaluate "policies=[nominal_tuned$S,robust_tuned$S,robust_warm_d005_sel_tuned$S,neither_warm_d005_sel_tuned$S]" \
    'labels=[nominal,robust,warm_d005_sel,neither_warm_d005_sel]' teacher=nominal_tuned$S attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0.95]' episodes=32 eval_seed=$((20000 + 1000 * K)) \
    workers=1 threads=1 progress=false plot=false run_dir=seed$K/eval
done
# Copied here: seed<K>/eval/ (config.yaml, episodes.csv, summary.csv, strongest.csv). The table of report-tuned.md,
# "NMAC events per flight hour":
python tools/exposure.py docs/results/exposure-seeds0-4
