#!/bin/bash
# issue 13: the tuned policies and the lambda_inv = 0.1 candidate, strongest suite, 24 episodes per R on the
# suite grid, each training seed against its own teacher and on reproduce's eval seed for that seed
cd /work/runs/tuned-cand
export PYTHONPATH=/work/runs/code-298ab74
while ! grep -q "^done" /work/runs/paper5.log 2>/dev/null; do sleep 30; done
for K in 0 1 2 3 4; do
  [ -f seed$K.done ] && continue
  if [ $K = 0 ]; then S=""; C=/work/runs/factors/p2_inv0.1; else S=_seed$K; C=/work/runs/inv01/seed$K
    while [ ! -f /work/runs/inv01/seed$K.done ]; do sleep 30; done; fi
  rm -rf seed$K/eval
  echo "$(date +%T) start seed$K" >> chain.log
  nice -n 19 /work/main/.venv/bin/python -m torchrl_suas.cli evaluate \
    "policies=[nominal_tuned$S,robust_tuned$S,neither_tuned$S,$C]" 'labels=[nominal,robust,neither,inv0.1]' \
    teacher=nominal_tuned$S attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' \
    episodes=24 eval_seed=$((20000 + 1000 * K)) workers=2 threads=1 progress=false run_dir=seed$K/eval > seed$K.log 2>&1
  rc=$?; echo "$(date +%T) seed$K rc=$rc" >> chain.log; [ $rc = 0 ] && touch seed$K.done
done
# headline.md and fig_strongest.png (nested bootstrap), from /work/main:
python tools/headline.py docs/results/tuned-candidate-5seeds --robust inv0.1 \
  --label "tuned preset and the lambda_inv = 0.1 candidate, 5 training seeds, 24 episodes per R:" \
  --figure docs/results/tuned-candidate-5seeds/fig_strongest.png > docs/results/tuned-candidate-5seeds/headline.md
