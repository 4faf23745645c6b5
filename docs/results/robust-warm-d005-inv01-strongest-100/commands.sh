#!/bin/bash
# Issue 13: robust_warm_d005 (the tuned robust stage from the teacher's weights, warm_start=true, with
# env.lambda_delay=0.005 at the 1x budget) with lambda_inv = 0.1 (0.01 in robust_warm_d005), code 3fe17a2, one thread,
# beside other jobs; each from its own shipped tuned stage config (teacher nominal_tuned[_seed<k>]). Seeds 0-4 in
# seed<k>/. Its neither control is neither_warm_d005 (lambda_inv =
# lambda_anchor = 0, docs/results/neither-warm-d005-strongest-100): the KL weights are the only difference.
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config warm_start=true \
    env.lambda_delay=0.005 lambda_inv=0.1 checkpoint_every=10 run_dir=wi-seed$K
done
# Shipped as robust_warm_d005_inv01_tuned (seed 0) and robust_warm_d005_inv01_tuned_seed<k>, evaluated alone under the
# issue's protocol on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  NAME=robust_warm_d005_inv01_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && NAME=robust_warm_d005_inv01_tuned && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[warm_d005_inv01]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# against its neither control, and beside robust_warm_d005 (lambda_inv = 0.01):
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-strongest-100 \
  --add docs/results/neither-warm-d005-strongest-100 --add docs/results/robust-warm-d005-inv01-strongest-100 \
  --robust warm_d005_inv01 --vs neither_warm_d005 --per-seed --figure docs/results/robust-warm-d005-inv01-strongest-100/fig_strongest.png
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-strongest-100 \
  --add docs/results/robust-warm-d005-inv01-strongest-100 --robust warm_d005_inv01 --vs warm_d005
