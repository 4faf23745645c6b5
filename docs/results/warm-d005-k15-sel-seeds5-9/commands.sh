#!/bin/bash
# Issue 13: the warm-start stage trained against a box 1.5x the paper's (kappa_scale=1.5, robust_warm_d005_k15) and
# its neither control (the same configs with lambda_inv = lambda_anchor = 0), both selected on validation traffic,
# for training seeds 5-9: the study of docs/results/warm-d005-k15-sel-strongest-100 and
# neither-warm-d005-k15-sel-strongest-100 on five more seeds. Code 087953d; one thread per job, two jobs on the two
# cores. The teachers are the shipped nominal_tuned_seed<K> (docs/results/tuned-seeds5-9). The test sweeps have 50
# episodes per R (seeds 0-4: 100), on the traffic of docs/results/tuned-seeds5-9 (the same eval_seed, episodes and
# grid), so the teachers' sweeps there pair with them.
for K in 5 6 7 8 9; do
  COMMON="seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 teacher=nominal_tuned_seed$K \
    warm_start=true env.lambda_delay=0.005 kappa_scale=1.5"
  # 1. train the two stages with a checkpoint every 10 iterations (a killed training continued with resume=<run_dir>)
  torchrl-suas robust run_dir=ks-seed$K $COMMON
  torchrl-suas robust run_dir=kn-seed$K $COMMON lambda_inv=0 lambda_anchor=0
  # 2. select each on validation traffic (eval seeds 70000 + 1000 K .. + 15, which the test sweep never meets)
  for RUN in ks kn; do
    python tools/select_checkpoint.py --run $RUN-seed$K --teacher nominal_tuned_seed$K --eval-seed $((70000 + 1000 * K)) \
      --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
      --out sel/$RUN-seed$K
  done
  # 3. ship the chosen checkpoints (the row of sel/<run>-seed$K/selection.csv with chosen = 1) and evaluate them
  #    under the protocol (50 episodes per R)
  python tools/ship_policy.py <the chosen checkpoint of ks-seed$K> robust_warm_d005_k15_sel_tuned_seed$K "<command>" \
    --extra trained_by_commit=087953d selected_by_commit=087953d selected_iteration=<its iteration>
  python tools/ship_policy.py <the chosen checkpoint of kn-seed$K> neither_warm_d005_k15_sel_tuned_seed$K "<command>" \
    --extra trained_by_commit=087953d selected_by_commit=087953d selected_iteration=<its iteration>
  torchrl-suas evaluate "policies=[<the chosen checkpoint of ks-seed$K>,<the chosen checkpoint of kn-seed$K>]" \
    'labels=[warm_d005_k15_sel,neither_warm_d005_k15_sel]' teacher=nominal_tuned_seed$K attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=50 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=seed$K/eval
  # 4. the same runs' final checkpoints under the same protocol
  torchrl-suas evaluate "policies=[ks-seed$K/checkpoints/final.pt,kn-seed$K/checkpoints/final.pt]" \
    'labels=[warm_d005_k15,neither_warm_d005_k15]' teacher=nominal_tuned_seed$K attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=50 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=last/seed$K/eval
done
# The sweeps ran on the chosen checkpoints' files; the shipped names hold the same weights. Copied here:
# seed<K>/eval/ (step 3), last/seed<K>/eval/ (step 4), selection/{ks,kn}/seed<K>/ (step 2: selection.md,
# selection.csv and the validation sweep; `ks` is the stage with the KL terms, `kn` its neither control).

D=docs/results
K04_KS=$D/warm-d005-k15-sel-strongest-100; K04_KN=$D/neither-warm-d005-k15-sel-strongest-100
# the tables of report-tuned.md, "The larger training box on ten training seeds":
# (1) the new seeds alone, a replication of the five-seed study on new seeds
python tools/headline.py $D/tuned-seeds5-9 --add $D/warm-d005-k15-sel-seeds5-9 --robust warm_d005_k15_sel \
  --vs neither_warm_d005_k15_sel --per-seed --power 1
# (2) seeds 0-4 on the first 50 episodes of each cell, to compare like with like
python tools/headline.py $D/tuned-strongest-100 --add $K04_KS --add $K04_KN --episodes 50 --robust warm_d005_k15_sel \
  --vs neither_warm_d005_k15_sel --power 1
# (3) all ten seeds pooled, the first 50 episodes of each cell, and its figure
python tools/headline.py $D/tuned-strongest-100 $D/tuned-seeds5-9 --add $K04_KS --add $K04_KN \
  --add $D/warm-d005-k15-sel-seeds5-9 --episodes 50 --robust warm_d005_k15_sel --vs neither_warm_d005_k15_sel \
  --power 1 --figure $D/warm-d005-k15-sel-seeds5-9/fig_strongest_all_seeds.png
# (4) seed by seed over ten seeds (each seed's whole sweep): the KL-term test with both sides selected; the control
#     against the control selected on the paper's box (neither_warm_d005_sel, ten seeds); the control against the
#     teachers
python tools/pooled_pairs.py --pair warm_d005_k15_sel=$K04_KS,$D/warm-d005-k15-sel-seeds5-9 \
  neither_warm_d005_k15_sel=$K04_KN,$D/warm-d005-k15-sel-seeds5-9
python tools/pooled_pairs.py --pair neither_warm_d005_k15_sel=$K04_KN,$D/warm-d005-k15-sel-seeds5-9 \
  neither_warm_d005_sel=$D/neither-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9
python tools/pooled_pairs.py --pair neither_warm_d005_k15_sel=$K04_KN,$D/warm-d005-k15-sel-seeds5-9 \
  nominal=$D/tuned-strongest-100,$D/tuned-seeds5-9
# (5) ten seeds, the KL-term test at the final checkpoints, and selection within the control's runs
python tools/pooled_pairs.py --pair warm_d005_k15=$K04_KS/last,$D/warm-d005-k15-sel-seeds5-9/last \
  neither_warm_d005_k15=$K04_KN/last,$D/warm-d005-k15-sel-seeds5-9/last
python tools/pooled_pairs.py --pair neither_warm_d005_k15_sel=$K04_KN,$D/warm-d005-k15-sel-seeds5-9 \
  neither_warm_d005_k15=$K04_KN/last,$D/warm-d005-k15-sel-seeds5-9/last
python tools/pooled_pairs.py --pair warm_d005_k15_sel=$K04_KS,$D/warm-d005-k15-sel-seeds5-9 \
  warm_d005_k15=$K04_KS/last,$D/warm-d005-k15-sel-seeds5-9/last
# pooled with the other pairs trained on ten seeds: docs/results/kl-pooled/commands.sh (final-ten-seeds.md,
# selected-ten-seeds.md)
# (6) when in training, on validation traffic (16 episodes per cell, the two first-order attacks), ten seeds
python tools/pooled_pairs.py --pair warm_d005_k15=$K04_KS,$D/warm-d005-k15-sel-seeds5-9/selection/ks \
  neither_warm_d005_k15=$K04_KN,$D/warm-d005-k15-sel-seeds5-9/selection/kn \
  --checkpoints 20 30 40 50 60 70 final --figure $D/warm-d005-k15-sel-seeds5-9/fig_checkpoints_validation.png
# (7) the scoreboard rows
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005_k15 neither_warm_d005_k15 warm_d005_k15_sel \
  neither_warm_d005_k15_sel
