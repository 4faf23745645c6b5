#!/bin/bash
# Issue 13: the tuned robust stage from the teacher's weights (warm_start=true) with the optional delay term
# env.lambda_delay=0.005, at the tuned preset's budget (2e6 agent-transitions), code a20240a, one thread, beside other
# jobs; each from its own shipped tuned stage config (teacher nominal_tuned[_seed<k>]). The seeds in seed<k>/ are the
# five seeds.
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config warm_start=true \
    env.lambda_delay=0.005 run_dir=wd-seed$K
done
# Shipped as robust_warm_d005_tuned (seed 0) and robust_warm_d005_tuned_seed<k>, evaluated alone under the issue's
# protocol on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  NAME=robust_warm_d005_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && NAME=robust_warm_d005_tuned && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[warm_d005]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=2 threads=1 progress=false run_dir=seed$K/eval
done
# beside the tuned policies and robust_x4_d005, on the seeds evaluated (--seeds: the same training runs on every side):
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-x4-d005-strongest-100 \
  --add docs/results/delay-screen-seed2/d005 --add docs/results/robust-warm-d005-strongest-100 --robust warm_d005 \
  --vs x4_d005 --per-seed --figure docs/results/robust-warm-d005-strongest-100/fig_strongest.png
