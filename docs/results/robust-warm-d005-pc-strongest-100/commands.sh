#!/bin/bash
# Issue 13: the warm-start stage (robust_warm_d005: warm_start=true, env.lambda_delay=0.005, the 1x budget) trained
# against its own critic: attack_target=policy_critic (ours; the paper's adversary differentiates the frozen teacher
# critic), the suite's strongest entry at R = 0.95. Code 74c5c48, one thread, beside other jobs; each from the config
# of its shipped robust_warm_d005 stage (teacher nominal_tuned[_seed<k>]). The same five training seeds.
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <the config of the shipped robust_warm_d005_tuned[_seed$K]> \
    attack_target=policy_critic checkpoint_every=10 run_dir=pc-seed$K
done
# Shipped as robust_warm_d005_pc_tuned (seed 0) and robust_warm_d005_pc_tuned_seed<k> (their final checkpoints),
# evaluated under the protocol on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  NAME=robust_warm_d005_pc_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && NAME=robust_warm_d005_pc_tuned && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[warm_d005_pc]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# against the last checkpoints of the same stage trained against the teacher's critic (the same seeds, config and
# checkpoint_every: docs/results/robust-warm-d005-last-strongest-100), and beside the tuned policies:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-last-strongest-100 \
  --add docs/results/robust-warm-d005-pc-strongest-100 --robust warm_d005_pc --vs warm_d005_last --per-seed \
  --figure docs/results/robust-warm-d005-pc-strongest-100/fig_strongest.png
