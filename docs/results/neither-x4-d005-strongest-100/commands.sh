#!/bin/bash
# Issue 13: the neither control (adversarial PPO alone: lambda_inv = lambda_anchor = 0) of robust_x4_d005, trained the
# same way (4x the budget, env.lambda_delay=0.005), training seeds 0-4 at code 676b956, one thread, beside other jobs
# (seeds 0 and 1 resumed once from their iteration-270 checkpoints):
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config total_agent_transitions=8000000 \
    env.lambda_delay=0.005 lambda_inv=0 lambda_anchor=0 run_dir=nx4-d005-seed$K
done
# Shipped as neither_x4_d005_tuned_seed<k>, evaluated alone on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  NAME=neither_x4_d005_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && NAME=neither_x4_d005_tuned && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[neither_x4_d005]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=2 threads=1 progress=false run_dir=seed$K/eval
done
# P(x4_d005 < its neither control), five seeds (the preset tuned_x4_d005's robust against its neither):
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-x4-d005-strongest-100 \
  --add docs/results/delay-screen-seed2/d005 --add docs/results/neither-x4-d005-strongest-100 --robust x4_d005 \
  --vs neither_x4_d005 --per-seed
