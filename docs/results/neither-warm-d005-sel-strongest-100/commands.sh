#!/bin/bash
# Issue 13: the neither control of the warm-start stage (neither_warm_d005: adversarial PPO alone, no KL terms) retrained
# with periodic checkpoints and selected by the same rule, on the same validation traffic, as robust_warm_d005_sel
# (docs/results/robust-warm-d005-sel-strongest-100). Code 96737d2 trained, e092ebc selected and evaluated; one thread,
# beside other jobs. Per training seed K (the seed-0 names have no _seed0 suffix):
for K in 0 1 2 3 4; do
  SRC=neither_warm_d005_tuned_seed$K; TEACHER=nominal_tuned_seed$K; NAME=neither_warm_d005_sel_tuned_seed$K
  [ $K = 0 ] && SRC=neither_warm_d005_tuned && TEACHER=nominal_tuned && NAME=neither_warm_d005_sel_tuned
  # 1. retrain the shipped stage with periodic checkpoints (its config: the "config" of $SRC.json, written as YAML, with
  #    checkpoint_every=10, run_dir=nv-seed$K and teacher=$TEACHER; seed 1 was stopped at iteration 20 and resumed)
  torchrl-suas robust --config-dir cfg/nv/seed$K --config-name config
  # 2. select on validation traffic (eval seeds 70000 + 1000 K .. + 31, which the test sweep never meets)
  python tools/select_checkpoint.py --run nv-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
    --out sel/nv-seed$K
  # 3. ship the chosen checkpoint and evaluate it under the protocol, on the traffic of tuned-strongest-100
  python tools/ship_policy.py <the chosen checkpoint> $NAME "<command>" --extra trained_by_commit=96737d2 \
    selected_by_commit=e092ebc selected_iteration=<its iteration>
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[neither_warm_d005_sel]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# seed<K>/selection.md and .csv, seed<K>/validation/: the validation sweep and table of each seed (from sel/nv-seed<K>)
# the KL-term test: the selected robust stage against its selected neither control
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
  --add docs/results/neither-warm-d005-sel-strongest-100 --robust warm_d005_sel --vs neither_warm_d005_sel --per-seed
