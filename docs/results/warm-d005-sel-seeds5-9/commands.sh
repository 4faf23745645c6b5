#!/bin/bash
# Issue 13: the warm-start stage with the delay term (robust_warm_d005) and its neither control (the same configs with
# lambda_inv = lambda_anchor = 0), both selected on validation traffic, for training seeds 5-9: the KL-term test of
# docs/results/robust-warm-d005-sel-strongest-100 and neither-warm-d005-sel-strongest-100 on five more seeds.
# Code 0bf8310; one thread per job, two jobs on the two cores. The teachers are the shipped nominal_tuned_seed<K>
# (docs/results/tuned-seeds5-9). The test sweeps have 50 episodes per R (seeds 0-4: 100), on the traffic of
# docs/results/tuned-seeds5-9 (the same eval_seed, episodes and grid), so the teachers' sweeps there pair with them.
for K in 5 6 7 8 9; do
  COMMON="seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 teacher=nominal_tuned_seed$K \
    warm_start=true env.lambda_delay=0.005"
  # 1. train the two stages with a checkpoint every 10 iterations
  torchrl-suas robust run_dir=wv-seed$K $COMMON
  torchrl-suas robust run_dir=nv-seed$K $COMMON lambda_inv=0 lambda_anchor=0
  # 2. select each on validation traffic (eval seeds 70000 + 1000 K .. + 31, which the test sweep never meets)
  for RUN in wv nv; do
    python tools/select_checkpoint.py --run $RUN-seed$K --teacher nominal_tuned_seed$K --eval-seed $((70000 + 1000 * K)) \
      --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
      --out sel/$RUN-seed$K
  done
  # 3. ship the chosen checkpoints and evaluate them under the protocol (50 episodes per R)
  python tools/ship_policy.py <the chosen checkpoint of wv-seed$K> robust_warm_d005_sel_tuned_seed$K "<command>" \
    --extra trained_by_commit=0bf8310 selected_by_commit=0bf8310 selected_iteration=<its iteration>
  python tools/ship_policy.py <the chosen checkpoint of nv-seed$K> neither_warm_d005_sel_tuned_seed$K "<command>" \
    --extra trained_by_commit=0bf8310 selected_by_commit=0bf8310 selected_iteration=<its iteration>
  torchrl-suas evaluate "policies=[robust_warm_d005_sel_tuned_seed$K,neither_warm_d005_sel_tuned_seed$K]" \
    'labels=[warm_d005_sel,neither_warm_d005_sel]' teacher=nominal_tuned_seed$K attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=50 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=seed$K/eval
done
# seed<K>/{wv,nv}-selection.md and .csv: the validation table of each run (from sel/<run>-seed<K>)
