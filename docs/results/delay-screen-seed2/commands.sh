#!/bin/bash
# Issue 13, efficiency: the tuned robust stage at 4x the budget with the optional delay term
# (env.lambda_delay, ScenarioConfig; 0 is the paper's reward), training seed 2 only (a one-seed screen), code 13e5352,
# one thread, beside other jobs; shipped as robust_x4_d001_tuned_seed2 and robust_x4_d005_tuned_seed2.
for W in 0.001:d001 0.005:d005; do
  torchrl-suas robust --config-dir <tuned seed 2 run>/seed2/robust --config-name config total_agent_transitions=8000000 \
    env.lambda_delay=${W%%:*} run_dir=dx4-${W##*:}-seed2
done
# The protocol on the traffic of docs/results/tuned-strongest-100/seed2 (eval seed 22000):
for TAG in d001 d005; do
  torchrl-suas evaluate "policies=[robust_x4_${TAG}_tuned_seed2]" "labels=[x4_$TAG]" teacher=nominal_tuned_seed2 \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=22000 workers=2 threads=1 progress=false run_dir=$TAG/seed2/eval
done
# seed 2's tables: every policy of that seed on the same traffic, P(x4_d001 < each reference)
python tools/headline.py docs/results/delay-screen-seed2/d001 --add docs/results/tuned-strongest-100 \
  --add docs/results/robust-x4-strongest-100 --robust x4_d001 --vs robust_x4
python tools/headline.py docs/results/delay-screen-seed2/d005 --add docs/results/delay-screen-seed2/d001 \
  --add docs/results/tuned-strongest-100 --add docs/results/robust-x4-strongest-100 --robust x4_d005 --vs robust_x4 --vs x4_d001
