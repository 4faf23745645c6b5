#!/bin/bash
# Issue 13: does checkpoint selection pick checkpoints that only gradient attacks find safe? The selected 2x stage
# (warm_d005_x2_sel, chosen iterations 130, 166 = the last, 150, 70, 150 of runs x2-seed<K>, code 717e918) against the
# same runs' last checkpoints (warm_d005_x2_last), on the traffic of their test sweeps (tuned-strongest-100: 100
# episodes per R), under the strongest suite and the gradient-free attacks of docs/results/extended-suite-seeds0-4,
# in the attack order of its joined sweeps (so that the two folders join).
# Written before any sweep of this study (the extended-suite study's sweeps of the selected checkpoints were running,
# none finished):
#   questions, training seeds 0-4, greedy and sampled:
#   (1) the within-run gain of selection at 2x: warm_d005_x2_sel - warm_d005_x2_last seed by seed at R = 0.95 and 0.5
#       under the eight entries (the 1x stage's: P(chosen < last) 0.68 / 0.76 at R = 0.95, section "Selection against
#       stopping at the end");
#   (2) masking by selection: is the chosen checkpoints' gain over the last ones smaller under the gradient-free
#       attacks (random_sign) than under the gradient ones (first_order@policy_critic), i.e. did the rule pick
#       checkpoints that mislead the gradient? (the per-attack tables of command 3)
# Seed 1's last checkpoint is its chosen one (iteration 166), so its sweep is the chosen checkpoint's rows of the
# joined extended-suite sweep, relabelled warm_d005_x2_last (written before any sweep, replacing a first plan to sweep
# it again as a check: evaluation is deterministic, shown by the nine-candidate study's check of seed 5).
# Code: the commit that adds this file; one thread per job, two at a time, after the extended-suite sweeps.
D=docs/results
OUT=$D/warm-d005-x2-last-seeds0-4
for K in 0 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[x2-seed$K/checkpoints/final.pt]" 'labels=[warm_d005_x2_last]' teacher=$TEACHER \
    'attacks=[first_order@teacher,first_order@policy_critic,pgd@policy_critic,policy_kl@policy_actor,random_sign,uniform,drag_off,shared_source]' \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=last/seed$K/eval
done
# Copied here: last/seed<K>/eval/ as $OUT/seed<K>/eval/ (config.yaml, episodes.csv, summary.csv, strongest.csv).
# Seed 1 (then its episodes.json and summary.md removed, as in every committed sweep):
python tools/merge_sweeps.py --sweep $D/extended-suite-seeds0-4/seed1/eval --policies warm_d005_x2_sel \
  --rename warm_d005_x2_sel=warm_d005_x2_last --out $OUT/seed1/eval
E=$D/extended-suite-seeds0-4
# 1. seed by seed, under the eight entries
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$E warm_d005_x2_last=$OUT
# 2. the last checkpoints' headline figures beside the chosen ones'
python tools/headline.py $E --add $OUT --robust warm_d005_x2_last --vs warm_d005_x2_sel --per-seed
# 3. per attack (question 2)
python tools/attack_table.py $E --add $OUT --r 0.5 0.95 --minus first_order@policy_critic random_sign
