#!/bin/bash
# Issue 13: the warm-start stage with the delay term (robust_warm_d005's configs) trained against a box 1.5x the
# paper's (kappa_scale=1.5: 90 m on x, y and d_g, 7.5 deg, 3 m/s; the evaluation suite keeps the paper's 60 m, 5 deg,
# 2 m/s), training seeds 0-4, selected on validation traffic by the rule of robust-warm-d005-sel-strongest-100 and
# tested under the protocol (100 episodes per R, the traffic of tuned-strongest-100). One factor against
# warm_d005_sel (the wv-seed<K> runs there: the same configs, seeds, teachers, selection rule and traffic). Its
# neither control was not trained. Code eb3deee, one thread per job, two jobs on the two cores.
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas robust run_dir=ks-seed$K seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 \
    teacher=$TEACHER warm_start=true env.lambda_delay=0.005 kappa_scale=1.5
  python tools/select_checkpoint.py --run ks-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' --out sel/ks-seed$K
  # the chosen checkpoint: the row of sel/ks-seed$K/selection.csv with chosen = 1
  NAME=robust_warm_d005_k15_sel_tuned_seed$K; [ $K = 0 ] && NAME=robust_warm_d005_k15_sel_tuned
  python tools/ship_policy.py <the chosen checkpoint> $NAME "<command>" --extra trained_by_commit=eb3deee \
    selected_by_commit=eb3deee selected_iteration=<its iteration>
  # the sweep ran on the chosen checkpoint file (the shipped $NAME holds the same weights)
  torchrl-suas evaluate "policies=[<the chosen checkpoint>]" 'labels=[warm_d005_k15_sel]' teacher=$TEACHER attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=seed$K/eval
done
# the same runs' final checkpoints under the same protocol (last/seed<K>/eval): the one-factor pair of
# robust-warm-d005-last-strongest-100 (the wv-seed<K> runs' final checkpoints)
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[ks-seed$K/checkpoints/final.pt]" 'labels=[warm_d005_k15]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=last/seed$K/eval
done
# Copied here: seed<K>/eval/, last/seed<K>/eval/ and seed<K>/ selection.md, selection.csv, validation/ (config.yaml, episodes.csv,
# strongest.csv, summary.csv of each evaluate folder).

D=docs/results
# the tables of report-tuned.md, "A larger training box": beside the same configs selected on the paper's box
# (warm_d005_sel, the wv-seed<K> runs) and their neither control, and the teachers
python tools/headline.py $D/tuned-strongest-100 --add $D/robust-warm-d005-sel-strongest-100 \
  --add $D/neither-warm-d005-sel-strongest-100 --add $D/warm-d005-k15-sel-strongest-100 --robust warm_d005_k15_sel \
  --vs warm_d005_sel --vs neither_warm_d005_sel --per-seed --power 1
# seed by seed against warm_d005_sel
python tools/pooled_pairs.py --pair warm_d005_k15_sel=$D/warm-d005-k15-sel-strongest-100 \
  warm_d005_sel=$D/robust-warm-d005-sel-strongest-100
# along training, on validation traffic: every checkpoint of the runs against the wv-seed<K> runs at the same iterations
python tools/pooled_pairs.py --pair warm_d005_k15=$D/warm-d005-k15-sel-strongest-100 \
  warm_d005=$D/robust-warm-d005-sel-strongest-100 --checkpoints 20 30 40 50 60 70 final
# its scoreboard rows
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005_k15_sel warm_d005_k15
# the final checkpoints against the wv-seed<K> runs' final checkpoints, and selection within the 1.5x runs
python tools/headline.py $D/tuned-strongest-100 --add $D/robust-warm-d005-last-strongest-100 \
  --add $D/warm-d005-k15-sel-strongest-100/last --robust warm_d005_k15 --vs warm_d005_last --per-seed
python tools/pooled_pairs.py --pair warm_d005_k15=$D/warm-d005-k15-sel-strongest-100/last \
  warm_d005_last=$D/robust-warm-d005-last-strongest-100
python tools/pooled_pairs.py --pair warm_d005_k15_sel=$D/warm-d005-k15-sel-strongest-100 warm_d005_k15=$D/warm-d005-k15-sel-strongest-100/last
# for scale: selection within the wv-seed<K> runs (the paper's box)
python tools/pooled_pairs.py --pair warm_d005_sel=$D/robust-warm-d005-sel-strongest-100 \
  warm_d005_last=$D/robust-warm-d005-last-strongest-100
