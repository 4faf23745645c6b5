#!/bin/bash
# Issue 13: checkpoint selection on validation traffic for the warm-start stage with the delay term (robust_warm_d005).
# Code 96737d2 trained, 96a9b5f selected; one thread, beside other jobs. Per training seed K (the seed-0 names have no
# _seed0 suffix):
for K in 0 1 2 3 4; do
  SRC=robust_warm_d005_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && SRC=robust_warm_d005_tuned && TEACHER=nominal_tuned
  # 1. retrain the shipped stage with periodic checkpoints (its config: the "config" of $SRC.json, written as YAML, with
  #    checkpoint_every=10; seeds 0 and 1 ran their first 20 iterations with checkpoint_every=12 and were resumed)
  torchrl-suas robust --config-dir cfg/wv/seed$K --config-name config run_dir=wv-seed$K
  # 2. select on validation traffic (eval seeds 70000 + 1000 K .. + 31, which the test sweep never meets)
  python tools/select_checkpoint.py --run wv-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
    --out sel/wv-seed$K
  # 3. ship the chosen checkpoint and evaluate it under the protocol, on the traffic of tuned-strongest-100
  NAME=robust_warm_d005_sel_tuned_seed$K; [ $K = 0 ] && NAME=robust_warm_d005_sel_tuned
  python tools/ship_policy.py <the chosen checkpoint> $NAME "<command>" --extra selected_iteration=<its iteration>
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[warm_d005_sel]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# seed<K>/selection.md and selection.csv: the validation table of each seed (copied from sel/wv-seed<K>)
# the validation table and figure (docs/training-dynamics.md):
python tools/selection_curves.py --out docs/results/robust-warm-d005-sel-strongest-100/fig_validation.png \
  $(for K in 0 1 2 3 4; do echo seed$K=docs/results/robust-warm-d005-sel-strongest-100/seed$K; done)
# the test tables, beside the unselected stage (shipped robust_warm_d005_tuned[_seed<k>], other training runs of the same
# configs: a retrain on this machine gave other weights) and robust_x4_d005:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-strongest-100 \
  --add docs/results/robust-warm-d005-sel-strongest-100 --robust warm_d005_sel --vs warm_d005 --per-seed \
  --figure docs/results/robust-warm-d005-sel-strongest-100/fig_strongest.png
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-x4-d005-strongest-100 \
  --add docs/results/delay-screen-seed2/d005 --add docs/results/neither-warm-d005-strongest-100 \
  --add docs/results/robust-warm-d005-sel-strongest-100 --robust warm_d005_sel --vs x4_d005 --vs neither_warm_d005 --per-seed
# 4. every checkpoint of each run on a second held-out traffic set (eval seeds 90000 + 1000 K, 16 episodes at R = 0.95):
#    seed<K>/heldout/ (code ed7a742)
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  python tools/select_checkpoint.py --run wv-seed$K --teacher $TEACHER --eval-seed $((90000 + 1000 * K)) --episodes 16 \
    --corruption-probs 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' --out heldout/wv-seed$K
done
# the split-half study of the rule on the validation episodes, and the transfer of each choice to the held-out set
R=docs/results/robust-warm-d005-sel-strongest-100
python tools/selection_reliability.py --splits 200 --windows 0 1 2 --out $R/selection_reliability.csv \
  $(for K in 0 1 2 3 4; do echo seed$K=$R/seed$K; done) --held-out $(for K in 0 1 2 3 4; do echo seed$K=$R/seed$K/heldout; done) \
  > $R/selection_reliability.md
# The nested-bootstrap intervals of docs/report-tuned.md, "Correction" (the first training of the stage, the same runs'
# last checkpoints, the selected checkpoints and the selected neither control, side by side):
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-strongest-100 \
  --add docs/results/robust-warm-d005-last-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
  --add docs/results/neither-warm-d005-sel-strongest-100 --robust warm_d005_sel --vs warm_d005_last \
  --vs neither_warm_d005_sel --vs warm_d005
# the two replications of the warm-start stage (its first training and the retrained runs' last checkpoints):
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-strongest-100 \
  --add docs/results/robust-warm-d005-last-strongest-100 --robust warm_d005 --vs warm_d005_last
