#!/bin/bash
# Issue 13: the mixed-adversary stage (docs/results/robust-warm-d005-mix-strongest-100) retrained with
# attack_mix_compact=true: each entry of the mixture runs only on the aircraft that drew it. The law of Xi is the
# same; the random draws (PGD's and MAD's random starts) differ, so these runs replicate the stage with other draws.
# Code 0ae60a3, one thread, beside one other job (a sweep or the other lane). cfg/seed<K>/config.yaml is the stage's
# config of seed K with attack_mix_compact: true and run_dir wmc-seed<K>. Not shipped.
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir cfg/seed$K --config-name config
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[wmc-seed$K/checkpoints/final.pt]" 'labels=[warm_d005_mix_compact]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# the two replications of the stage side by side (the full-mixture runs shipped as robust_warm_d005_mix_tuned):
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-mix-strongest-100 \
  --add docs/results/robust-warm-d005-mix-compact-strongest-100 --robust warm_d005_mix_compact --vs warm_d005_mix \
  --per-seed --power 1
# the CPU of each run (cpu_time of its final checkpoint), against the full-mixture runs' 1174-1265 (the counters of
# torchrl_suas/pretrained/robust_warm_d005_mix_tuned[_seed<k>].json):
python - <<'PY'
import torch
for k in range(5):
    state = torch.load(f"wmc-seed{k}/checkpoints/final.pt", weights_only=True)["state"]
    print(k, round(float(state["counters"]["cpu_time"])))
PY
