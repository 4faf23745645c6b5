#!/bin/bash
# Issue 13: checkpoint selection on validation traffic for the stage trained against its own critic
# (robust_warm_d005_pc: warm_start=true, env.lambda_delay=0.005, attack_target=policy_critic, the 1x budget), by the rule
# of docs/results/robust-warm-d005-sel-strongest-100. Code 74c5c48 trained (docs/results/robust-warm-d005-pc-strongest-100),
# 5987dac selected and evaluated; one thread, beside other jobs. Per training seed K (the seed-0 names have no _seed0
# suffix):
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  # 1. select on validation traffic (eval seeds 70000 + 1000 K .. + 31, which the test sweep never meets)
  python tools/select_checkpoint.py --run pc-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
    --out sel/pc-seed$K
  # 2. ship the chosen checkpoint and evaluate it under the protocol, on the traffic of tuned-strongest-100
  NAME=robust_warm_d005_pc_sel_tuned_seed$K; [ $K = 0 ] && NAME=robust_warm_d005_pc_sel_tuned
  python tools/ship_policy.py <the chosen checkpoint> $NAME "<command>" --extra selected_iteration=<its iteration>
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[warm_d005_pc_sel]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# seed<K>/selection.md and selection.csv: the validation table of each seed (copied from sel/pc-seed<K>)
# the test tables: against the selected stage trained against the teacher's critic (the same selection rule and
# validation traffic) and against the same pc runs' last checkpoints:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
  --add docs/results/robust-warm-d005-pc-strongest-100 --add docs/results/robust-warm-d005-pc-sel-strongest-100 \
  --robust warm_d005_pc_sel --vs warm_d005_sel --vs warm_d005_pc --per-seed \
  --figure docs/results/robust-warm-d005-pc-sel-strongest-100/fig_strongest.png
