#!/bin/bash
# Issue 13: the warm-start stage (robust_warm_d005: the tuned robust stage from the teacher's weights, warm_start=true,
# env.lambda_delay=0.005, 1x budget) with Adam's learning rate annealed linearly from 2.5e-4 to 0 over the budget
# (lr_schedule=linear, ours), code bb500bb, one thread, two runs at a time. Each run's config is that of the retrained
# warm-start run wv-seed<K> (docs/results/robust-warm-d005-last-strongest-100; checkpoint_every=10) with
# lr_schedule=linear: the matched pair of the constant-rate stage stopped at its end (label warm_d005_last).
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config warm_start=true \
    env.lambda_delay=0.005 lr_schedule=linear checkpoint_every=10 run_dir=wa-seed$K
done
# The final checkpoints, shipped as robust_warm_d005_lra_tuned (seed 0) and robust_warm_d005_lra_tuned_seed<k>,
# under the protocol on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[wa-seed$K/checkpoints/final.pt]" 'labels=[warm_d005_lra]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# every checkpoint on the validation traffic of the constant-rate runs' selection (seed<K>/selection.md and
# selection.csv, seed<K>/validation: copied from sel/wa-seed<K>; the final checkpoints were shipped, not the choices)
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  python tools/select_checkpoint.py --run wa-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
    --out sel/wa-seed$K
done
R=docs/results/robust-warm-d005-lra-strongest-100
python tools/selection_curves.py --out $R/fig_validation.png $(for K in 0 1 2 3 4; do echo seed$K=$R/seed$K; done)
python tools/selection_reliability.py --splits 200 --windows 0 1 2 --out $R/selection_reliability.csv \
  $(for K in 0 1 2 3 4; do echo seed$K=$R/seed$K; done) > $R/selection_reliability.md
# against the constant-rate runs stopped at their end (the matched pair) and at their safest validation checkpoint:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
  --add docs/results/robust-warm-d005-last-strongest-100 --add docs/results/robust-warm-d005-lra-strongest-100 \
  --robust warm_d005_lra --vs warm_d005_last --per-seed --power 1 \
  --figure docs/results/robust-warm-d005-lra-strongest-100/fig_strongest.png
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
  --add docs/results/robust-warm-d005-last-strongest-100 --add docs/results/robust-warm-d005-lra-strongest-100 \
  --robust warm_d005_lra --vs warm_d005_sel
