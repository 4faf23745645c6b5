#!/bin/bash
# Issue 13: the neither control (lambda_inv = lambda_anchor = 0) of robust_warm_d005_lin: the tuned robust stage
# from the teacher's weights (warm_start=true) with env.lambda_delay=0.005 and c_H annealed linearly to 0
# (entropy_schedule=linear), at the 1x budget, code 3fe17a2, one thread, beside other jobs; each from its own
# shipped tuned stage config (teacher nominal_tuned[_seed<k>]). The seeds in seed<k>/ are the ones trained and evaluated
# so far.
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config warm_start=true \
    env.lambda_delay=0.005 entropy_schedule=linear lambda_inv=0 lambda_anchor=0 checkpoint_every=10 run_dir=nl-seed$K
done
# Shipped as neither_warm_d005_lin_tuned (seed 0) and neither_warm_d005_lin_tuned_seed<k>, evaluated alone under the
# issue's protocol on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  NAME=neither_warm_d005_lin_tuned_seed$K; TEACHER=nominal_tuned_seed$K
  [ $K = 0 ] && NAME=neither_warm_d005_lin_tuned && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[$NAME]" 'labels=[neither_warm_d005_lin]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# robust_warm_d005_lin against its neither control, on the seeds both were evaluated on:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-lin-strongest-100 \
  --add docs/results/neither-warm-d005-lin-strongest-100 --robust warm_d005_lin --vs neither_warm_d005_lin --seeds 0 --per-seed
