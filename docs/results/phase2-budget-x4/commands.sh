#!/bin/bash
# A two-seed screen (issue 13): the tuned robust stage at 4x the budget (8e6 agent-transitions), training seeds 2 and 3,
# code 17ab462, one thread each, two at a time (about 21 min each; shipped as robust_x4_tuned_seed2/3), then the strongest
# suite at 24 episodes per R (run on the run folders' final.pt, which the shipped files copy).
for K in 2 3; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config total_agent_transitions=8000000 run_dir=p2x4-seed$K
done
for K in 2 3; do
  torchrl-suas evaluate "policies=[nominal_tuned_seed$K,robust_tuned_seed$K,robust_x4_tuned_seed$K]" \
    'labels=[nominal,robust,robust_x4]' teacher=nominal_tuned_seed$K attacks=strongest 'action_modes=[greedy,sampled]' \
    'corruption_probs=[0,0.35,0.95]' episodes=24 eval_seed=$((20000 + 1000 * K)) workers=2 threads=1 progress=false run_dir=seed$K/eval
done
python tools/headline.py . --robust robust_x4 --per-seed
