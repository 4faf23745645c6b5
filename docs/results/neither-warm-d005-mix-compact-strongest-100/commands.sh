#!/bin/bash
# Issue 13: the last checkpoints of the mix-compact neither control (runs nmc-seed<K>, trained by
# docs/results/neither-warm-d005-mix-compact-sel-strongest-100/commands.sh), under the protocol on the traffic of
# tuned-strongest-100: with the stage's last checkpoints (docs/results/robust-warm-d005-mix-compact-strongest-100), the
# mixed-adversary KL-term pair retrained, at the final checkpoint. Code f7e7c08, one thread, beside two other jobs.
# Seed 2's last checkpoint is also the control's chosen one, and its sweep equals that folder's seed2/eval episode for
# episode (every column but the label). Not shipped. Per training seed K:
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[nmc-seed$K/checkpoints/final.pt]" 'labels=[neither_warm_d005_mix_compact]' \
    teacher=$TEACHER attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' \
    episodes=100 eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# the KL-term test at the final checkpoint, and the control's chosen checkpoints against its last ones:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-mix-compact-strongest-100 \
  --add docs/results/neither-warm-d005-mix-compact-strongest-100 --add docs/results/neither-warm-d005-mix-compact-sel-strongest-100 \
  --robust warm_d005_mix_compact --vs neither_warm_d005_mix_compact --per-seed --power 1
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/neither-warm-d005-mix-compact-strongest-100 \
  --add docs/results/neither-warm-d005-mix-compact-sel-strongest-100 --robust neither_warm_d005_mix_compact_sel \
  --vs neither_warm_d005_mix_compact
