#!/bin/bash
# Issue 13: the neither control (adversarial PPO alone: lambda_inv = lambda_anchor = 0) of robust_x4_d005, trained the
# same way (4x the budget, env.lambda_delay=0.005), training seeds 2 and 3 at code 676b956, one thread, beside other jobs:
for K in 2 3; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config total_agent_transitions=8000000 \
    env.lambda_delay=0.005 lambda_inv=0 lambda_anchor=0 run_dir=nx4-d005-seed$K
done
# Shipped as neither_x4_d005_tuned_seed<k>, evaluated alone on the traffic of docs/results/tuned-strongest-100:
for K in 2 3; do
  torchrl-suas evaluate "policies=[neither_x4_d005_tuned_seed$K]" 'labels=[neither_x4_d005]' teacher=nominal_tuned_seed$K \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=2 threads=1 progress=false run_dir=seed$K/eval
done
# P(x4_d005 < its neither control) on the seeds both were trained for (--seeds: the same training runs on both sides):
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-x4-d005-strongest-100 \
  --add docs/results/delay-screen-seed2/d005 --add docs/results/neither-x4-d005-strongest-100 --robust x4_d005 \
  --vs neither_x4_d005 --seeds 2 3 --per-seed
