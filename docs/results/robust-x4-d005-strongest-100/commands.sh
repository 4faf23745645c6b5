#!/bin/bash
# Issue 13: the tuned robust stage at 4x the budget with the optional delay term env.lambda_delay=0.005
# (ScenarioConfig; 0 is the paper's reward), training seeds 0, 1, 3 and 4 at code 676b956, one thread each, beside other
# jobs (seed 2 is docs/results/delay-screen-seed2: the same command at 13e5352). Each from its own shipped tuned stage
# config (teacher nominal_tuned[_seed<k>]):
for K in 0 1 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config total_agent_transitions=8000000 \
    env.lambda_delay=0.005 run_dir=dx4-d005-seed$K
done
# Shipped as robust_x4_d005_tuned (seed 0) and robust_x4_d005_tuned_seed<k>, then evaluated alone under the issue's
# protocol on the traffic of docs/results/tuned-strongest-100 (same eval_seed, episodes, grid and suite):
for K in 0 1 3 4; do
  NAME=robust_x4_d005_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && NAME=robust_x4_d005_tuned && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[x4_d005]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=2 threads=1 progress=false run_dir=seed$K/eval
done
# five seeds (seed 2 from the screen), beside the tuned policies and robust_x4:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-x4-strongest-100 \
  --add docs/results/robust-x4-d005-strongest-100 --add docs/results/delay-screen-seed2/d005 --robust x4_d005 \
  --vs robust_x4 --per-seed --figure docs/results/robust-x4-d005-strongest-100/fig_strongest.png
