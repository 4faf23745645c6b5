#!/bin/bash
# Issue 13: the neither control (lambda_inv = lambda_anchor = 0, adversarial PPO alone) of the warm-start stage trained
# against its own critic (docs/results/robust-warm-d005-pc-strongest-100): the same configs, seeds, teachers and
# checkpoint_every, with both KL terms off. Code 1f5b71f (the training code of 74c5c48), one thread, two at a time.
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <the config of the shipped robust_warm_d005_pc_tuned[_seed$K]> \
    lambda_inv=0 lambda_anchor=0 checkpoint_every=10 run_dir=npc-seed$K
done
# Shipped as neither_warm_d005_pc_tuned (seed 0) and neither_warm_d005_pc_tuned_seed<k> (their final checkpoints),
# evaluated under the protocol on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  NAME=neither_warm_d005_pc_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && NAME=neither_warm_d005_pc_tuned && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[neither_warm_d005_pc]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# (run here with policies=[npc-seed$K/checkpoints/final.pt], the weights shipped; config.yaml records that path)
# the KL-term test for this adversary: the robust stage against its neither control, final checkpoints of both
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-pc-strongest-100 \
  --add docs/results/neither-warm-d005-pc-strongest-100 --robust warm_d005_pc --vs neither_warm_d005_pc --per-seed \
  --power 1 --figure docs/results/neither-warm-d005-pc-strongest-100/fig_strongest.png
