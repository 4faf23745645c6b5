#!/bin/bash
# Issue 13: the neither control (lambda_inv = lambda_anchor = 0: adversarial PPO alone) of the warm-start stage trained
# against a box 1.5x the paper's (docs/results/warm-d005-k15-sel-strongest-100): the same configs, seeds, teachers,
# selection rule and traffic, training seeds 0-4. Its KL-term test, selected and at the final checkpoint. Code
# 087953d, one thread per job, two jobs on the two cores.
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas robust run_dir=kn-seed$K seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 \
    teacher=$TEACHER warm_start=true env.lambda_delay=0.005 kappa_scale=1.5 lambda_inv=0 lambda_anchor=0
  python tools/select_checkpoint.py --run kn-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' --out sel/kn-seed$K
  # the chosen checkpoint: the row of sel/kn-seed$K/selection.csv with chosen = 1
  NAME=neither_warm_d005_k15_sel_tuned_seed$K; [ $K = 0 ] && NAME=neither_warm_d005_k15_sel_tuned
  python tools/ship_policy.py <the chosen checkpoint> $NAME "<command>" --extra trained_by_commit=087953d \
    selected_by_commit=087953d selected_iteration=<its iteration>
  # the sweep ran on the chosen checkpoint file (the shipped $NAME holds the same weights)
  torchrl-suas evaluate "policies=[<the chosen checkpoint>]" 'labels=[neither_warm_d005_k15_sel]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=seed$K/eval
  # the final checkpoint under the same protocol
  torchrl-suas evaluate "policies=[kn-seed$K/checkpoints/final.pt]" 'labels=[neither_warm_d005_k15]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=last/seed$K/eval
done
# Copied here: seed<K>/eval/, last/seed<K>/eval/ and seed<K>/ selection.md, selection.csv, validation/ (config.yaml,
# episodes.csv, strongest.csv, summary.csv of each evaluate folder).

D=docs/results
# the tables of report-tuned.md, "The neither control of the larger training box": the KL-term test, selected
python tools/headline.py $D/tuned-strongest-100 --add $D/warm-d005-k15-sel-strongest-100 \
  --add $D/neither-warm-d005-k15-sel-strongest-100 --robust warm_d005_k15_sel --vs neither_warm_d005_k15_sel --per-seed --power 1
# the control's own criteria, and seed by seed against the control selected on the paper's box (neither_warm_d005_sel)
python tools/headline.py $D/tuned-strongest-100 --add $D/neither-warm-d005-k15-sel-strongest-100 \
  --add $D/neither-warm-d005-sel-strongest-100 --robust neither_warm_d005_k15_sel --vs neither_warm_d005_sel --per-seed
python tools/pooled_pairs.py --pair warm_d005_k15_sel=$D/warm-d005-k15-sel-strongest-100 \
  neither_warm_d005_k15_sel=$D/neither-warm-d005-k15-sel-strongest-100
python tools/pooled_pairs.py --pair neither_warm_d005_k15_sel=$D/neither-warm-d005-k15-sel-strongest-100 \
  neither_warm_d005_sel=$D/neither-warm-d005-sel-strongest-100
# the KL-term test at the final checkpoints
python tools/headline.py $D/tuned-strongest-100 --add $D/warm-d005-k15-sel-strongest-100/last \
  --add $D/neither-warm-d005-k15-sel-strongest-100/last --robust warm_d005_k15 --vs neither_warm_d005_k15 --per-seed
python tools/pooled_pairs.py --pair warm_d005_k15=$D/warm-d005-k15-sel-strongest-100/last \
  neither_warm_d005_k15=$D/neither-warm-d005-k15-sel-strongest-100/last
# selection within the control's runs: the chosen checkpoints against the final ones
python tools/pooled_pairs.py --pair neither_warm_d005_k15_sel=$D/neither-warm-d005-k15-sel-strongest-100 \
  neither_warm_d005_k15=$D/neither-warm-d005-k15-sel-strongest-100/last
# pooled with the other matched pairs: docs/results/kl-pooled/commands.sh (final-with-k15.md, selected-with-k15.md)
# along training, on validation traffic: every checkpoint of the two sides at the same iterations
python tools/pooled_pairs.py --pair warm_d005_k15=$D/warm-d005-k15-sel-strongest-100 \
  neither_warm_d005_k15=$D/neither-warm-d005-k15-sel-strongest-100 --checkpoints 20 30 40 50 60 70 final
# the scoreboard rows
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005_k15 neither_warm_d005_k15 warm_d005_k15_sel \
  neither_warm_d005_k15_sel
