#!/bin/bash
# Issue 13: checkpoint selection on validation traffic for the neither control trained against its own critic
# (docs/results/neither-warm-d005-pc-strongest-100; runs npc-seed<K>, trained by 1f5b71f), by the rule and on the
# validation traffic of docs/results/robust-warm-d005-pc-sel-strongest-100: the matched control of
# robust_warm_d005_pc_sel_tuned. Code 737b34b selected and evaluated; one thread, two at a time. Per training seed K
# (the seed-0 names have no _seed0 suffix):
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  # 1. select on validation traffic (eval seeds 70000 + 1000 K .. + 31, which the test sweep never meets)
  python tools/select_checkpoint.py --run npc-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
    --out sel/npc-seed$K
  # 2. ship the chosen checkpoint and evaluate it under the protocol, on the traffic of tuned-strongest-100
  NAME=neither_warm_d005_pc_sel_tuned_seed$K; [ $K = 0 ] && NAME=neither_warm_d005_pc_sel_tuned
  python tools/ship_policy.py <the chosen checkpoint> $NAME "<command>" --extra selected_iteration=<its iteration>
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[neither_warm_d005_pc_sel]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# seed<K>/selection.md, selection.csv and validation/: the validation sweep of each seed (copied from sel/npc-seed<K>)
# the KL-term test for the own-critic adversary with both sides selected by the same rule:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-pc-sel-strongest-100 \
  --add docs/results/neither-warm-d005-pc-sel-strongest-100 --add docs/results/neither-warm-d005-pc-strongest-100 \
  --robust warm_d005_pc_sel --vs neither_warm_d005_pc_sel --vs neither_warm_d005_pc --per-seed --power 1 \
  --figure docs/results/neither-warm-d005-pc-sel-strongest-100/fig_strongest.png
