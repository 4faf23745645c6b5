#!/bin/bash
# Issue 13: the warm-start stage with the delay term (robust_warm_d005's configs) trained on an extended curriculum,
# the paper's staged R list plus R = 0.75 and 0.95 (so that the last quarter of the budget meets the corruption rates
# of the test's decisive cell; the paper's and every earlier stage's curriculum ends at R = 0.5), training seeds 5-9.
# One factor against the runs of docs/results/warm-d005-sel-seeds5-9 (wv-seed<K>: the same configs, seeds, teachers
# and code but the curriculum); its neither control was not trained (the session's time). Code 219e316 (the same
# training and evaluation code as 0bf8310), one thread per job, two jobs on the two cores.
for K in 5 6 7 8 9; do
  torchrl-suas robust run_dir=hr-seed$K seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 \
    teacher=nominal_tuned_seed$K warm_start=true env.lambda_delay=0.005 'curriculum=[0,0.05,0.15,0.25,0.35,0.5,0.75,0.95]'
  # the final checkpoint under the protocol, 50 episodes per R, the traffic of docs/results/tuned-seeds5-9
  torchrl-suas evaluate "policies=[hr-seed$K/checkpoints/final.pt]" 'labels=[warm_d005_hr]' teacher=nominal_tuned_seed$K \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=50 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=seed$K/eval
done
# Each run's checkpoints scored on validation traffic by the rule of warm-d005-sel-seeds5-9 (eval seeds 70000 + 1000 K,
# 16 episodes at R = 0 and 0.95, the two first-order attacks); the chosen checkpoints were not taken to the test
for K in 5 6 7 8 9; do
  python tools/select_checkpoint.py --run hr-seed$K --teacher nominal_tuned_seed$K --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' --out sel/hr-seed$K
done
# Copied here: seed<K>/eval/ (config.yaml, episodes.csv, strongest.csv, summary.csv) and selection/seed<K>/
# (selection.md, selection.csv, validation/).

D=docs/results
# the tables of report-tuned.md, "The curriculum extended to R = 0.95": against the same configs' final checkpoints
# on the paper's curriculum (warm-d005-sel-seeds5-9/last) and their selected ones, beside the teachers
python tools/headline.py $D/tuned-seeds5-9 --add $D/warm-d005-hr-seeds5-9 --add $D/warm-d005-sel-seeds5-9/last \
  --robust warm_d005_hr --vs warm_d005 --vs neither_warm_d005 --per-seed
python tools/headline.py $D/tuned-seeds5-9 --add $D/warm-d005-hr-seeds5-9 --add $D/warm-d005-sel-seeds5-9 \
  --robust warm_d005_hr --vs warm_d005_sel --vs neither_warm_d005_sel --per-seed --power 1
# seed by seed
python tools/pooled_pairs.py --pair warm_d005_hr=$D/warm-d005-hr-seeds5-9 warm_d005=$D/warm-d005-sel-seeds5-9/last
python tools/pooled_pairs.py --pair warm_d005_hr=$D/warm-d005-hr-seeds5-9 warm_d005_sel=$D/warm-d005-sel-seeds5-9
# its scoreboard rows
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005_hr warm_d005
# along training, on validation traffic: the extended curriculum's checkpoints against the paper curriculum's runs
python tools/pooled_pairs.py --pair warm_d005_hr=$D/warm-d005-hr-seeds5-9/selection \
  warm_d005=$D/warm-d005-sel-seeds5-9/selection/wv --checkpoints 20 30 40 50 60 70 final
