#!/bin/bash
# Issue 13: the last (final) checkpoints of the five retrained warm-start runs whose selected checkpoints are
# robust_warm_d005_sel_tuned[_seed<k>] (docs/results/robust-warm-d005-sel-strongest-100; runs wv-seed<K>), under the
# issue's protocol on the same traffic: the paired comparison of selection against stopping at the end. Code e092ebc.
# Seeds 1-3 were killed part-way and finished with evaluate resume= (the outputs of an uninterrupted sweep).
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[wv-seed$K/checkpoints/final.pt]" 'labels=[warm_d005_last]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
  --add docs/results/robust-warm-d005-last-strongest-100 --robust warm_d005_sel --vs warm_d005_last --per-seed
