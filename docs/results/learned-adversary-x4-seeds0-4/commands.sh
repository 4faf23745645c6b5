#!/bin/bash
# Follow-up of docs/results/learned-adversary-seeds0-4: every director at 4x. The 1x directors (2e6
# agent-transitions) were far from converged: the seed-0 stage's director, continued to 8e6, caused 20.62 / 23.86
# NMAC/episode at R = 0.95 against its 1x rows' 9.50 / 10.99 and the suite's 2.37 / 3.59, and at 1x the teachers'
# directors learned more often than the stage's, so a comparison of policies under the 1x directors compares their
# directors' training as much as the policies. Here every director of that study is continued from its 1x final
# checkpoint to 8e6 (as the seed-0 stage's was), so that each victim meets an adversary of the same budget.
# Written before any training of this study:
#   questions, seeds 0-4, 100 episodes per R, greedy and sampled, each seed against its own teacher, on the test
#   traffic, joined with the nine-entry sweeps of the 1x study (the 4x director's entry labelled pa_ad@adversary in
#   its own sweep; the 1x study's rows stay where they are):
#   (1) at R = 0.95, the 4x directors' NMAC/episode against the 1x directors' and the suite's, per policy and seed;
#   (2) the headline with the 4x director in place of the 1x one: the IQM ratio of warm_d005_x2_sel to nominal,
#       P(stage < control) at R = 0.5 and 0.95, the low-R cells;
#   (3) does the ranking of stage, control and teacher at R = 0.95 change when every victim's adversary has 4x?
# Code: f46477b for the trainings and sweeps (the 1x study's); two jobs at a time.
D=docs/results
ONE=$D/learned-adversary-seeds0-4
OUT=$D/learned-adversary-x4-seeds0-4
for K in 0 1 2 3 4; do
  S=_seed$K; [ $K = 0 ] && S=
  for P in warm_d005_x2_sel:robust_warm_d005_x2_sel_tuned neither_warm_d005_x2_sel:neither_warm_d005_x2_sel_tuned \
           nominal:nominal_tuned; do
    L=${P%%:*}; V=${P#*:}$S
    # seed 0's stage: already run by the 1x study (its command 4, director $ONE/directors/warm_d005_x2_sel-seed0-x4.pt)
    [ $L-$K = warm_d005_x2_sel-0 ] && continue
    torchrl-suas adversary victim=$V seed=$K threads=1 progress=false total_agent_transitions=8000000 \
      run_dir=long/$L-seed$K-x4 resume=adv/$L-seed$K/checkpoints/final.pt
    python tools/strip_checkpoint.py long/$L-seed$K-x4 $OUT/directors/$L-seed$K-x4.pt
  done
done
# The sweeps, the joins and the analyses follow the 1x study's commands (evaluate with the 4x directors,
# run_dir=learned-x4/seed<K>), written into this file before the first sweep.
