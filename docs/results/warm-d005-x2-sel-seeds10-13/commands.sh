#!/bin/bash
# Issue 13: the selected 2x stage (warm_d005_x2_sel) and its neither control (neither_warm_d005_x2_sel) on the held-out
# training seeds 10-13, with the configs, selection rule and validation traffic of seeds 0-9
# (docs/results/warm-d005-x2-sel-seeds5-9). The 2x stage was chosen for replication because it led on seeds 0-4, and
# the ten-seed rows include those seeds; seeds 10-13 played no part in any choice. Their teachers and the 1x selected
# pair exist (docs/results/tuned-warm-d005-sel-seeds10-13, reproduce preset=tuned_warm_d005_sel), so the test sweeps
# below run on that folder's traffic (50 episodes per R, eval seed 20000 + 1000 K) and pair with its teachers.
# Written before any of its results (every training of this study had just started):
#   questions, read at R = 0.95 and R = 0.5, greedy and sampled:
#   (1) the IQM ratio of the 2x stage to the teachers, on seeds 10-13 alone and on fourteen seeds (0-13, the first 50
#       episodes of every cell), against 1/3;
#   (2) the KL-term test at 2x, P(warm_d005_x2_sel < neither_warm_d005_x2_sel) and the seed-by-seed difference with
#       its sign-flip p, on seeds 10-13 alone and on fourteen seeds;
#   (3) the budget, seed by seed on fourteen seeds: each 2x side against the 1x side selected by the same rule;
#   (4) the interaction, seed by seed on fourteen seeds: (2x stage - 2x control) - (1x stage - 1x control), whether
#       the KL terms gain more at 2x than at 1x (tools/pooled_pairs.py --interaction).
# Four seeds alone: a sign-flip test over four has p >= 0.125, so (1) and (2) on seeds 10-13 alone are read as
# replication of direction, the fourteen-seed rows as the estimates.
# Code e055156. One thread per job, two jobs at a time (a two-lane queue); a training stopped by the end of a session
# continues with resume=<run_dir>.
for K in 10 11 12 13; do
  COMMON="seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 teacher=nominal_tuned_seed$K \
    warm_start=true env.lambda_delay=0.005 total_agent_transitions=4000000"
  # 1. train the two stages
  torchrl-suas robust run_dir=wx2-seed$K $COMMON
  torchrl-suas robust run_dir=nx2-seed$K $COMMON lambda_inv=0 lambda_anchor=0
  # 2. select each on validation traffic (eval seeds 70000 + 1000 K .. + 15, which the test sweep never meets)
  for RUN in wx2 nx2; do
    python tools/select_checkpoint.py --run $RUN-seed$K --teacher nominal_tuned_seed$K --eval-seed $((70000 + 1000 * K)) \
      --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
      --workers 1 --threads 1 --out sel/$RUN-seed$K
  done
  # 3. the chosen checkpoints under the protocol, on the traffic of tuned-warm-d005-sel-seeds10-13
  torchrl-suas evaluate "policies=[<the chosen checkpoint of wx2-seed$K>,<the chosen checkpoint of nx2-seed$K>]" \
    'labels=[warm_d005_x2_sel,neither_warm_d005_x2_sel]' teacher=nominal_tuned_seed$K attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=50 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=eval/seed$K/eval
done
# Shipped: robust_warm_d005_x2_sel_tuned_seed<K> and neither_warm_d005_x2_sel_tuned_seed<K> (python tools/ship_policy.py
# <the chosen checkpoint> ... --extra trained_by_commit=e055156 selected_by_commit=e055156 selected_iteration=<its
# iteration>). Copied here: seed<K>/eval/ (step 3) and selection/{wx2,nx2}/seed<K>/ (step 2: selection.csv,
# selection.md and the validation sweep; wx2 is the stage with the KL terms, nx2 its neither control).

D=docs/results
X04W=$D/warm-d005-x2-sel-seeds0-4; X04N=$D/neither-warm-d005-x2-sel-seeds0-4; X59=$D/warm-d005-x2-sel-seeds5-9
X1013=$D/warm-d005-x2-sel-seeds10-13; T1013=$D/tuned-warm-d005-sel-seeds10-13
W1=$D/robust-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9,$T1013
N1=$D/neither-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9,$T1013
# (1), (2) the held-out seeds alone
python tools/headline.py $T1013 --add $X1013 --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel --per-seed --power 1
# (1), (2) fourteen seeds pooled, the first 50 episodes of each cell, and its figure
python tools/headline.py $D/tuned-strongest-100 $D/tuned-seeds5-9 $T1013 --add $X04W --add $X04N --add $X59 \
  --add $X1013 --episodes 50 --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel --power 1 \
  --figure $X1013/fig_strongest_fourteen_seeds.png
# (2) seed by seed, fourteen seeds (each seed's whole sweep), and the held-out seeds alone
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59,$X1013 neither_warm_d005_x2_sel=$X04N,$X59,$X1013
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X1013 neither_warm_d005_x2_sel=$X1013
# (3) the budget with and without the KL terms, fourteen seeds
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59,$X1013 warm_d005_sel=$W1
python tools/pooled_pairs.py --pair neither_warm_d005_x2_sel=$X04N,$X59,$X1013 neither_warm_d005_sel=$N1
# (4) the interaction, fourteen seeds
python tools/pooled_pairs.py --interaction \
  --pair warm_d005_x2_sel=$X04W,$X59,$X1013 neither_warm_d005_x2_sel=$X04N,$X59,$X1013 \
  --pair warm_d005_sel=$W1 neither_warm_d005_sel=$N1
# the stage against the teachers, seed by seed, fourteen seeds
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59,$X1013 \
  nominal=$D/tuned-strongest-100,$D/tuned-seeds5-9,$T1013
# when in training, on validation traffic (16 episodes per cell, the two first-order attacks), fourteen seeds
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59/selection/wx2,$X1013/selection/wx2 \
  neither_warm_d005_x2_sel=$X04N,$X59/selection/nx2,$X1013/selection/nx2 \
  --checkpoints 20 40 60 80 100 120 140 final --figure $X1013/fig_checkpoints_validation.png
# per flight hour on the held-out seeds, the stage against its control (the teachers' sweeps of
# tuned-warm-d005-sel-seeds10-13 have no flight_hours column; changed to this before any result)
python tools/exposure.py $X1013 --reference neither_warm_d005_x2_sel --r 0.95
# the scoreboard rows
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005_x2_sel neither_warm_d005_x2_sel
