#!/bin/bash
# Issue 13: the neither control of the selected 2x stage (docs/results/warm-d005-x2-sel-seeds0-4): the same configs
# (warm start, delay term 0.005, 4e6 agent-transitions, a checkpoint every 10 iterations) with lambda_inv = lambda_anchor
# = 0, i.e. adversarial PPO alone; selected by the same rule on the same validation traffic; tested at 100 episodes per R
# on the traffic of tuned-strongest-100. Training seeds 0-4. Written before any of its results:
#   question: at twice the phase-2 budget, with selection, do the KL terms make the stage safer than adversarial PPO
#   alone? Criterion 3 of the issue: P(warm_d005_x2_sel < neither_warm_d005_x2_sel) >= 0.75 at R >= 0.5 in both modes
#   (nested bootstrap), read with the seed-by-seed differences and their sign-flip p. Also read as for every row of the
#   scoreboard: its IQM ratio to the teachers against 1/3, its low-R cells, its delay, decisiveness.
# Code 7c33526 trained, selected and evaluated. One thread per job, two jobs at a time (a two-lane queue).
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas robust run_dir=nx2-seed$K seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 \
    teacher=$TEACHER warm_start=true env.lambda_delay=0.005 total_agent_transitions=4000000 lambda_inv=0 lambda_anchor=0
  python tools/select_checkpoint.py --run nx2-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
    --workers 1 --threads 1 --out sel/nx2-seed$K
  torchrl-suas evaluate "policies=[<the chosen checkpoint of sel/nx2-seed$K/selection.csv>]" \
    'labels=[neither_warm_d005_x2_sel]' teacher=$TEACHER attacks=strongest 'action_modes=[greedy,sampled]' \
    'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 \
    progress=false plot=false run_dir=eval100/seed$K/eval
done
# Copied here: seed<K>/eval/ (config.yaml, episodes.csv, summary.csv, strongest.csv of eval100/seed<K>/eval),
# seed<K>/selection.{csv,md} and seed<K>/validation/ (of sel/nx2-seed<K>); shipped: neither_warm_d005_x2_sel_tuned[_seed<K>]
# (python tools/ship_policy.py <the chosen checkpoint> ... --extra selected_iteration=<its iteration>).
D=docs/results
# 1. the tables of report-tuned.md, "The neither control of the 2x stage": the 2x pair beside the teachers and the
#    selected 1x pair
python tools/headline.py $D/tuned-strongest-100 --add $D/warm-d005-x2-sel-seeds0-4 --add $D/neither-warm-d005-x2-sel-seeds0-4 \
  --add $D/robust-warm-d005-sel-strongest-100 --add $D/neither-warm-d005-sel-strongest-100 \
  --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel --vs neither_warm_d005_sel --per-seed --power 1
# 2. seed by seed: the KL terms at 2x (the 2x stage against its control), and the budget without the KL terms (the 2x
#    control against the selected 1x control)
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$D/warm-d005-x2-sel-seeds0-4 \
  neither_warm_d005_x2_sel=$D/neither-warm-d005-x2-sel-seeds0-4
python tools/pooled_pairs.py --pair neither_warm_d005_x2_sel=$D/neither-warm-d005-x2-sel-seeds0-4 \
  neither_warm_d005_sel=$D/neither-warm-d005-sel-strongest-100
# 3. the scoreboard rows
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005_x2_sel neither_warm_d005_x2_sel
# 4. per flight hour: the 2x stage against its control (both sweeps count flight_hours)
for R in 0.5 0.95; do
  python tools/exposure.py $D/warm-d005-x2-sel-seeds0-4 --add $D/neither-warm-d005-x2-sel-seeds0-4 \
    --reference neither_warm_d005_x2_sel --r $R
done
# 5. the validation curves of the control (docs/training-dynamics.md)
python tools/selection_curves.py --out $D/neither-warm-d005-x2-sel-seeds0-4/fig_validation.png \
  $(for K in 0 1 2 3 4; do echo seed$K=$D/neither-warm-d005-x2-sel-seeds0-4/seed$K; done)
