#!/bin/bash
# Issue 13: the selected 2x stage (warm_d005_x2_sel, docs/results/warm-d005-x2-sel-seeds0-4) and its neither control
# (neither_warm_d005_x2_sel, docs/results/neither-warm-d005-x2-sel-seeds0-4) on training seeds 5-9: a replication on
# new seeds, with the same configs, selection rule and validation traffic. Written before any of its results, after
# seeds 0-4 of both had been evaluated:
#   question: do the 2x stage's gains of seeds 0-4 hold on five new seeds? Read at R = 0.95 and R = 0.5, greedy and
#   sampled: (1) the KL-term test, P(warm_d005_x2_sel < neither_warm_d005_x2_sel) and the seed-by-seed differences with
#   their sign-flip p, on seeds 5-9 alone and on all ten; (2) the IQM ratio to the teachers against 1/3 on seeds 5-9
#   alone and on all ten (seeds 5-9 at 50 episodes per R on the traffic of docs/results/tuned-seeds5-9, as every
#   seeds-5-9 study; ten-seed tables pool each seed's whole sweep).
# Code 7c33526 (the code of the seeds 0-4 control). One thread per job,
# two jobs at a time (a two-lane queue); a training stopped by the end of a session continues with resume=<run_dir>.
for K in 5 6 7 8 9; do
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
  # 3. the chosen checkpoints under the protocol, 50 episodes per R on the traffic of tuned-seeds5-9
  torchrl-suas evaluate "policies=[<the chosen checkpoint of wx2-seed$K>,<the chosen checkpoint of nx2-seed$K>]" \
    'labels=[warm_d005_x2_sel,neither_warm_d005_x2_sel]' teacher=nominal_tuned_seed$K attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=50 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=eval/seed$K/eval
done
# Shipped: robust_warm_d005_x2_sel_tuned_seed<K> and neither_warm_d005_x2_sel_tuned_seed<K> (python tools/ship_policy.py
# <the chosen checkpoint> ... --extra trained_by_commit=7c33526 selected_by_commit=7c33526 selected_iteration=<its
# iteration>). Copied here: seed<K>/eval/ (step 3) and selection/{wx2,nx2}/seed<K>/ (step 2: selection.csv,
# selection.md and the validation sweep; wx2 is the stage with the KL terms, nx2 its neither control).

D=docs/results
X04W=$D/warm-d005-x2-sel-seeds0-4; X04N=$D/neither-warm-d005-x2-sel-seeds0-4; X59=$D/warm-d005-x2-sel-seeds5-9
# the tables of report-tuned.md, "The 2x pair on ten training seeds":
# (1) the new seeds alone, a replication of the five-seed study on new seeds
python tools/headline.py $D/tuned-seeds5-9 --add $X59 --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel \
  --per-seed --power 1
# (2) seeds 0-4 on the first 50 episodes of each cell, to compare like with like
python tools/headline.py $D/tuned-strongest-100 --add $X04W --add $X04N --episodes 50 --robust warm_d005_x2_sel \
  --vs neither_warm_d005_x2_sel --power 1
# (3) all ten seeds pooled, the first 50 episodes of each cell, and its figure
python tools/headline.py $D/tuned-strongest-100 $D/tuned-seeds5-9 --add $X04W --add $X04N --add $X59 --episodes 50 \
  --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel --power 1 --figure $X59/fig_strongest_all_seeds.png
# (4) seed by seed over ten seeds (each seed's whole sweep): the KL-term test; the budget with and without the KL
#     terms (each 2x side against the 1x side selected by the same rule, ten seeds); the stage against the teachers
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59 neither_warm_d005_x2_sel=$X04N,$X59
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59 \
  warm_d005_sel=$D/robust-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9
python tools/pooled_pairs.py --pair neither_warm_d005_x2_sel=$X04N,$X59 \
  neither_warm_d005_sel=$D/neither-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59 nominal=$D/tuned-strongest-100,$D/tuned-seeds5-9
# pooled with the other pairs selected on ten seeds: docs/results/kl-pooled/commands.sh (selected-ten-seeds-with-x2.md)
# (5) when in training, on validation traffic (16 episodes per cell, the two first-order attacks), ten seeds
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X04W,$X59/selection/wx2 \
  neither_warm_d005_x2_sel=$X04N,$X59/selection/nx2 \
  --checkpoints 20 40 60 80 100 120 140 final --figure $X59/fig_checkpoints_validation.png
# (6) the scoreboard rows
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005_x2_sel neither_warm_d005_x2_sel
# Added after the results (not pre-stated): the seed-by-seed comparisons of (4) on the new seeds alone, the
# replication of the five-seed study's seed-by-seed reading
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X59 neither_warm_d005_x2_sel=$X59
python tools/pooled_pairs.py --pair warm_d005_x2_sel=$X59 warm_d005_sel=$D/warm-d005-sel-seeds5-9
# per flight hour on the new seeds, the stage against its control (the teachers' sweeps there have no flight_hours)
python tools/exposure.py $X59 --reference neither_warm_d005_x2_sel --r 0.95
