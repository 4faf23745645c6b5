#!/bin/bash
# Issue 13: checkpoint selection on validation traffic of the compact-mixture replication of the mixed-adversary stage
# (docs/results/robust-warm-d005-mix-compact-strongest-100, runs wmc-seed<K>, checkpoints every 10 iterations), by the
# rule of docs/results/robust-warm-d005-sel-strongest-100. Its selections and test sweeps were made by the commands of
# docs/results/neither-warm-d005-mix-compact-sel-strongest-100/commands.sh, beside those of its neither control.
# The chosen checkpoints against the same runs' final ones:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-mix-compact-strongest-100 \
  --add docs/results/robust-warm-d005-mix-compact-sel-strongest-100 --robust warm_d005_mix_compact_sel \
  --vs warm_d005_mix_compact --per-seed
