#!/bin/bash
# Issue 13: the warm-start stage with the delay term at 2x the phase-2 budget (4e6 agent-transitions, about 163
# iterations), a checkpoint every 10 iterations, and the selection rule of robust-warm-d005-sel-strongest-100, training
# seeds 0-4. Written before any of its results:
#   question: selection picks the safest checkpoint on validation traffic, and along the 1x runs the NMACs under attack
#   swing by up to 3.6x between checkpoints; a run twice as long offers twice the candidates and more training under
#   attack. Is the selected 2x stage safer than the selected 1x stage (warm_d005_sel) at R = 0.95 under the strongest
#   attack, in both modes (P(x2 < 1x) with its nested-bootstrap CI, and seed by seed)? Its IQM ratio to the teachers
#   against the target 1/3, its low-R cells and its delay are read as for every row of the scoreboard.
#   Test sweep: 100 episodes per R, the traffic of tuned-strongest-100 (the protocol).
# Written after the plan changed, before the 100-episode sweeps: the first plan evaluated 50 episodes per R and called
# them "the first 50 of the traffic of tuned-strongest-100". They are not: all (R, episode) airspaces of a sweep are one
# batched rollout, and its traffic depends on the batch size, so a 50-episode sweep meets other airspaces (headline.py
# refuses to join it). Seed 0's 50-episode sweep had finished (1.96 greedy / 3.56 sampled NMAC/episode at R = 0.95) and
# was seen before the switch; it is not used. The question and analyses are unchanged.
# Code: 717e918 trained all five runs and selected seeds 0-2; fb42b44 (the same training and evaluation code plus the
# flight_hours metric) selected seeds 3-4 and ran every test sweep. One thread per job, two jobs at a time (a two-lane
# queue over the tasks below).
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas robust run_dir=x2-seed$K seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 \
    teacher=$TEACHER warm_start=true env.lambda_delay=0.005 total_agent_transitions=4000000
  python tools/select_checkpoint.py --run x2-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
    --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
    --workers 1 --threads 1 --out sel/x2-seed$K
  torchrl-suas evaluate "policies=[<the chosen checkpoint of sel/x2-seed$K/selection.csv>]" 'labels=[warm_d005_x2_sel]' \
    teacher=$TEACHER attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' \
    episodes=100 eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=eval100/seed$K/eval
done
# Copied here: seed<K>/eval/ (config.yaml, episodes.csv, summary.csv, strongest.csv of eval100/seed<K>/eval),
# seed<K>/selection.{csv,md} and seed<K>/validation/ (of sel/x2-seed<K>); shipped: robust_warm_d005_x2_sel_tuned[_seed<K>]
# (python tools/ship_policy.py <the chosen checkpoint> ... --extra selected_iteration=<its iteration>).
D=docs/results
# 1. the tables of report-tuned.md, "The selected warm-start stage at 2x the budget": beside the teachers, the selected
#    1x stage and its selected control, and the 4x stage (cold start, delay term, final checkpoints)
python tools/headline.py $D/tuned-strongest-100 --add $D/robust-warm-d005-sel-strongest-100 \
  --add $D/neither-warm-d005-sel-strongest-100 --add $D/robust-x4-d005-strongest-100 --add $D/delay-screen-seed2/d005 \
  --add $D/warm-d005-x2-sel-seeds0-4 --robust warm_d005_x2_sel --vs warm_d005_sel --vs neither_warm_d005_sel \
  --vs x4_d005 --per-seed --power 1
# 2. seed by seed, against the selected 1x stage
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$D/warm-d005-x2-sel-seeds0-4 warm_d005_sel=$D/robust-warm-d005-sel-strongest-100
# 3. its scoreboard row
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005_x2_sel warm_d005_sel
# 4. the validation curves (docs/training-dynamics.md)
python tools/selection_curves.py --out $D/warm-d005-x2-sel-seeds0-4/fig_validation.png \
  $(for K in 0 1 2 3 4; do echo seed$K=$D/warm-d005-x2-sel-seeds0-4/seed$K; done)
