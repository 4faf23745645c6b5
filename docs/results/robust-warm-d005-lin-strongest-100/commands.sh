#!/bin/bash
# Issue 13: robust_warm_d005 (the tuned robust stage from the teacher's weights, warm_start=true, with
# env.lambda_delay=0.005 at the 1x budget) with its entropy coefficient c_H = 0.01 annealed linearly to 0 over the budget
# (entropy_schedule=linear), code 3fe17a2, one thread, beside other jobs; each from its own
# shipped tuned stage config (teacher nominal_tuned[_seed<k>]); seeds 0-4 in seed<k>/. Its neither control was not run:
# the stage is worse than robust_warm_d005 over five seeds (docs/report-tuned.md).
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config warm_start=true \
    env.lambda_delay=0.005 entropy_schedule=linear checkpoint_every=10 run_dir=wl-seed$K
done
# Shipped as robust_warm_d005_lin_tuned (seed 0) and robust_warm_d005_lin_tuned_seed<k>, evaluated alone under the
# issue's protocol on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  NAME=robust_warm_d005_lin_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && NAME=robust_warm_d005_lin_tuned && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[warm_d005_lin]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# beside the tuned policies and robust_warm_d005 (c_H constant):
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-strongest-100 \
  --add docs/results/robust-warm-d005-lin-strongest-100 --robust warm_d005_lin --vs warm_d005 --per-seed --figure docs/results/robust-warm-d005-lin-strongest-100/fig_strongest.png
