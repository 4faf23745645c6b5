#!/bin/bash
# Issue 13: the neither control of the mixed-adversary stage (docs/results/robust-warm-d005-mix-strongest-100): the
# same configs with lambda_inv = lambda_anchor = 0, so the pair differs only in the KL terms of eq:full_actor_loss
# (the KL-term test with that adversary). Code 23aa010, one thread, two to three runs at a time. Shipped as
# neither_warm_d005_mix_tuned (seed 0) and neither_warm_d005_mix_tuned_seed<k> (final checkpoints).
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir cfg/seed$K --config-name config
done
# The test sweeps under the protocol (code b214a2e, two at a time; outputs in seed<K>/eval), on the traffic of
# docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  POLICY=neither_warm_d005_mix_tuned_seed$K; [ $K = 0 ] && POLICY=neither_warm_d005_mix_tuned
  torchrl-suas evaluate "policies=[$POLICY]" 'labels=[neither_warm_d005_mix]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# the KL-term test with this adversary (docs/report-tuned.md, "Training against a mixed adversary"):
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-mix-strongest-100 \
  --add docs/results/neither-warm-d005-mix-strongest-100 --robust warm_d005_mix --vs neither_warm_d005_mix \
  --per-seed --power 1
