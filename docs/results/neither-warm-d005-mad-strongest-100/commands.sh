#!/bin/bash
# Issue 13: the neither control of robust_warm_d005_mad (docs/results/robust-warm-d005-mad-strongest-100): the same
# stage and the same adversary (its own MAD attack, attack=policy_kl attack_target=policy_actor) with both KL terms off
# (lambda_inv = lambda_anchor = 0: adversarial PPO alone, without SA-PPO's regulariser). Code e38aef3, one thread, two
# to four runs at a time. Each run's config is that of the retrained constant-rate neither control nv-seed<K>
# (neither_warm_d005_sel_tuned's runs) with the adversary changed.
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config warm_start=true \
    env.lambda_delay=0.005 lambda_inv=0 lambda_anchor=0 checkpoint_every=10 attack=policy_kl attack_target=policy_actor \
    run_dir=nk-seed$K
done
# The final checkpoints, shipped as neither_warm_d005_mad_tuned (seed 0) and neither_warm_d005_mad_tuned_seed<k>,
# under the protocol on the traffic of docs/results/tuned-strongest-100 (seed<K>/eval):
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[nk-seed$K/checkpoints/final.pt]" 'labels=[neither_warm_d005_mad]' \
    teacher=$TEACHER attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' \
    episodes=100 eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# the KL-term test with this adversary:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-mad-strongest-100 \
  --add docs/results/neither-warm-d005-mad-strongest-100 --robust warm_d005_mad --vs neither_warm_d005_mad \
  --per-seed --power 1
