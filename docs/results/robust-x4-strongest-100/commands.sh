#!/bin/bash
# Issue 13: the tuned robust stage at 4x the budget (8e6 agent-transitions), training seeds 0-4, each from its own
# shipped tuned stage config (teacher nominal_tuned[_seed<k>]); seeds 2 and 3 trained at code 17ab462 in one session,
# seeds 0, 1 and 4 at 17ab462 in the next, one thread each, two at a time (about 23-50 min each, beside other jobs).
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config total_agent_transitions=8000000 run_dir=p2x4-seed$K
done
# Shipped as robust_x4_tuned (seed 0) and robust_x4_tuned_seed<k>, then evaluated alone under the protocol on
# the traffic of docs/results/tuned-strongest-100 (same eval_seed, episodes, grid and suite), so that
# tools/headline.py --add joins it to the nominal, robust and neither sweeps there:
for K in 0 1 2 3 4; do
  NAME=robust_x4_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && NAME=robust_x4_tuned && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[robust_x4]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=2 threads=1 progress=false run_dir=seed$K/eval
done
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-x4-strongest-100 --robust robust_x4 --per-seed \
  --figure docs/results/robust-x4-strongest-100/fig_strongest.png
