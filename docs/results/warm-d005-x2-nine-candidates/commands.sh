#!/bin/bash
# Issue 13: budget or candidates? The selected 2x stage (warm_d005_x2_sel) beats the selected 1x stage (warm_d005_sel)
# seed by seed on ten seeds (-1.57 / -1.34 NMAC/episode at R = 0.95, greedy / sampled), but its runs offer the rule 16-18
# candidate checkpoints (every 10 of about 163 iterations) against the 1x runs' 9 (every 10 of about 82). Here the same
# rule picks among the 2x runs' checkpoints at multiples of 20 iterations and the last one (9 candidates, as many as a
# 1x run's, spread over twice the training; tools/reselect_checkpoint.py, from the runs' finished validation sweeps,
# whose rows do not depend on the other candidates). Labels: warm_d005_x2_sel9 and neither_warm_d005_x2_sel9.
# Written before any test sweep of this study (the reselected iterations of seeds 0-9 were computed from committed
# validation tables; no test result of a reselected checkpoint existed):
#   questions, seed by seed at R = 0.95 and R = 0.5, greedy and sampled, on every seed with a finished 2x pair (0-9,
#   and 10-13 once docs/results/warm-d005-x2-sel-seeds10-13 is complete):
#   (1) the budget at an equal number of candidates: warm_d005_x2_sel9 - warm_d005_sel (and the neither sides);
#   (2) the number of candidates at an equal budget: warm_d005_x2_sel - warm_d005_x2_sel9 (and the neither sides);
#   (3) the KL terms at 2x with 9 candidates: warm_d005_x2_sel9 - neither_warm_d005_x2_sel9.
#   (1) + (2) is the 2x-against-1x difference already reported; the study says which part carries it.
# Test sweeps: where the reselected checkpoint is the one the 17-candidate rule chose, its test sweep is that
# checkpoint's existing one (evaluation is deterministic: the same checkpoint on the same traffic gives the same
# rows), copied with the new label; otherwise the checkpoint is swept under the seed's protocol (seeds 0-4: 100
# episodes per R on the traffic of tuned-strongest-100; seeds 5-13: 50 episodes per R on the traffic of their
# teachers' sweeps). One copied seed is swept again as a check of that determinism (wx2 seed 5).
# Code: the commit that adds this file (tools/reselect_checkpoint.py); one thread per job, two jobs at a time.
D=docs/results
declare -A SELW=([0]=$D/warm-d005-x2-sel-seeds0-4/seed0 [1]=$D/warm-d005-x2-sel-seeds0-4/seed1
  [2]=$D/warm-d005-x2-sel-seeds0-4/seed2 [3]=$D/warm-d005-x2-sel-seeds0-4/seed3 [4]=$D/warm-d005-x2-sel-seeds0-4/seed4)
declare -A SELN=([0]=$D/neither-warm-d005-x2-sel-seeds0-4/seed0 [1]=$D/neither-warm-d005-x2-sel-seeds0-4/seed1
  [2]=$D/neither-warm-d005-x2-sel-seeds0-4/seed2 [3]=$D/neither-warm-d005-x2-sel-seeds0-4/seed3
  [4]=$D/neither-warm-d005-x2-sel-seeds0-4/seed4)
for K in 5 6 7 8 9; do SELW[$K]=$D/warm-d005-x2-sel-seeds5-9/selection/wx2/seed$K
  SELN[$K]=$D/warm-d005-x2-sel-seeds5-9/selection/nx2/seed$K; done
for K in 10 11 12 13; do SELW[$K]=$D/warm-d005-x2-sel-seeds10-13/selection/wx2/seed$K
  SELN[$K]=$D/warm-d005-x2-sel-seeds10-13/selection/nx2/seed$K; done
OUT=$D/warm-d005-x2-nine-candidates
for K in 0 1 2 3 4 5 6 7 8 9 10 11 12 13; do
  for SIDE in w n; do
    FROM=${SELW[$K]}; LABEL=warm_d005_x2_sel; [ $SIDE = n ] && FROM=${SELN[$K]} && LABEL=neither_warm_d005_x2_sel
    # 1. the rule among 9 candidates
    python tools/reselect_checkpoint.py --from $FROM --every 20 --out $OUT/selection/${SIDE}x2/seed$K
    # 2. its test sweep: a copy of the 17-candidate choice's sweep (the same checkpoint) relabelled ${LABEL}9, or
    TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
    EPISODES=50; [ $K -lt 5 ] && EPISODES=100
    torchrl-suas evaluate "policies=[<the reselected checkpoint>]" "labels=[${LABEL}9]" teacher=$TEACHER \
      attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=$EPISODES \
      eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=eval/${SIDE}x2-seed$K
  done
done
# Copied here: selection/{wx2,nx2}/seed<K>/ (step 1) and seed<K>/eval/ (step 2: both sides' sweeps in one folder,
# config.yaml of the first; the rows of each side labelled warm_d005_x2_sel9 / neither_warm_d005_x2_sel9);
# selection/<side>x2/seed<K>/test says which (same: copied; swept: step 2 ran); check/seed5/eval/: the check sweep.

X2W=$D/warm-d005-x2-sel-seeds0-4,$D/warm-d005-x2-sel-seeds5-9; X2N=$D/neither-warm-d005-x2-sel-seeds0-4,$D/warm-d005-x2-sel-seeds5-9
W1=$D/robust-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9
N1=$D/neither-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9
# ten seeds (0-9); with seeds 10-13: add ,$D/warm-d005-x2-sel-seeds10-13 to X2W and X2N and
# ,$D/tuned-warm-d005-sel-seeds10-13 to W1 and N1
# (1) the budget at 9 candidates, with and without the KL terms
python tools/pooled_pairs.py --pair warm_d005_x2_sel9=$OUT warm_d005_sel=$W1
python tools/pooled_pairs.py --pair neither_warm_d005_x2_sel9=$OUT neither_warm_d005_sel=$N1
# (2) the candidates at 2x, with and without the KL terms
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X2W warm_d005_x2_sel9=$OUT
python tools/pooled_pairs.py --pair neither_warm_d005_x2_sel=$X2N neither_warm_d005_x2_sel9=$OUT
# (3) the KL terms at 2x with 9 candidates
python tools/pooled_pairs.py --pair warm_d005_x2_sel9=$OUT neither_warm_d005_x2_sel9=$OUT
