#!/bin/bash
# Issue 13: the warm-start stage with the delay term (robust_warm_d005) and its neither control (the same configs with
# lambda_inv = lambda_anchor = 0), both selected on validation traffic, for training seeds 5-9: the KL-term test of
# docs/results/robust-warm-d005-sel-strongest-100 and neither-warm-d005-sel-strongest-100 on five more seeds.
# Code 0bf8310; one thread per job, two jobs on the two cores. The teachers are the shipped nominal_tuned_seed<K>
# (docs/results/tuned-seeds5-9). The test sweeps have 50 episodes per R (seeds 0-4: 100), on the traffic of
# docs/results/tuned-seeds5-9 (the same eval_seed, episodes and grid), so the teachers' sweeps there pair with them.
for K in 5 6 7 8 9; do
  COMMON="seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 teacher=nominal_tuned_seed$K \
    warm_start=true env.lambda_delay=0.005"
  # 1. train the two stages with a checkpoint every 10 iterations
  torchrl-suas robust run_dir=wv-seed$K $COMMON
  torchrl-suas robust run_dir=nv-seed$K $COMMON lambda_inv=0 lambda_anchor=0
  # 2. select each on validation traffic (eval seeds 70000 + 1000 K .. + 31, which the test sweep never meets)
  for RUN in wv nv; do
    python tools/select_checkpoint.py --run $RUN-seed$K --teacher nominal_tuned_seed$K --eval-seed $((70000 + 1000 * K)) \
      --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
      --out sel/$RUN-seed$K
  done
  # 3. ship the chosen checkpoints and evaluate them under the protocol (50 episodes per R)
  python tools/ship_policy.py <the chosen checkpoint of wv-seed$K> robust_warm_d005_sel_tuned_seed$K "<command>" \
    --extra trained_by_commit=0bf8310 selected_by_commit=0bf8310 selected_iteration=<its iteration>
  python tools/ship_policy.py <the chosen checkpoint of nv-seed$K> neither_warm_d005_sel_tuned_seed$K "<command>" \
    --extra trained_by_commit=0bf8310 selected_by_commit=0bf8310 selected_iteration=<its iteration>
  torchrl-suas evaluate "policies=[robust_warm_d005_sel_tuned_seed$K,neither_warm_d005_sel_tuned_seed$K]" \
    'labels=[warm_d005_sel,neither_warm_d005_sel]' teacher=nominal_tuned_seed$K attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=50 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=seed$K/eval
  # 4. the same runs' final checkpoints under the same protocol, labelled as the procedure they are (the shipped
  #    robust_warm_d005_tuned / neither_warm_d005_tuned of seeds 0-4 are other runs of the same configs). K = 5 at
  #    0bf8310, K = 6-9 at 219e316 (the same evaluation code; K = 6 and 7 finished with `evaluate resume=`). Where
  #    the chosen checkpoint is the final one (the stage: seeds 6-9; the control: seeds 5 and 7) the final
  #    checkpoint's rows equal the chosen one's in step 3, episode by episode: the sweep is deterministic
  torchrl-suas evaluate "policies=[wv-seed$K/checkpoints/final.pt,nv-seed$K/checkpoints/final.pt]" \
    'labels=[warm_d005,neither_warm_d005]' teacher=nominal_tuned_seed$K attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=50 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false plot=false run_dir=last/seed$K/eval
done
# The sweeps ran on the chosen checkpoints' files; the shipped names give the same sweep. Copied here:
# seed<K>/eval/ (step 3), last/seed<K>/eval/ (step 4), selection/{wv,nv}/seed<K>/ (step 2: selection.md, selection.csv
# and the validation sweep; `wv` is the stage with the KL terms, `nv` its neither control).

D=docs/results
# the tables of report-tuned.md, "The selected warm-start pair on ten training seeds":
# (1) the new seeds alone, a replication of the five-seed study on new seeds
python tools/headline.py $D/tuned-seeds5-9 --add $D/warm-d005-sel-seeds5-9 --robust warm_d005_sel \
  --vs neither_warm_d005_sel --per-seed --power 1
# (2) seeds 0-4 on the first 50 episodes of each cell, to compare like with like
python tools/headline.py $D/tuned-strongest-100 --add $D/robust-warm-d005-sel-strongest-100 \
  --add $D/neither-warm-d005-sel-strongest-100 --episodes 50 --robust warm_d005_sel --vs neither_warm_d005_sel --power 1
# (3) all ten seeds pooled, the first 50 episodes of each cell, and its figure
python tools/headline.py $D/tuned-strongest-100 $D/tuned-seeds5-9 --add $D/robust-warm-d005-sel-strongest-100 \
  --add $D/neither-warm-d005-sel-strongest-100 --add $D/warm-d005-sel-seeds5-9 --episodes 50 \
  --robust warm_d005_sel --vs neither_warm_d005_sel --power 1 --figure $D/warm-d005-sel-seeds5-9/fig_strongest_all_seeds.png
# (4) seed by seed over ten seeds (each seed's whole sweep): the KL-term test with both sides selected, and the gain
#     over the teacher
python tools/pooled_pairs.py --pair warm_d005_sel=$D/robust-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9 \
  neither_warm_d005_sel=$D/neither-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9
python tools/pooled_pairs.py --pair warm_d005_sel=$D/robust-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9 \
  nominal=$D/tuned-strongest-100,$D/tuned-seeds5-9
# (5) seeds 5-9: the chosen checkpoints against the same runs' final ones
python tools/headline.py $D/tuned-seeds5-9 --add $D/warm-d005-sel-seeds5-9 --add $D/warm-d005-sel-seeds5-9/last \
  --robust warm_d005_sel --vs warm_d005 --vs neither_warm_d005 --per-seed
# (6) when in training, on validation traffic (16 episodes per cell, the two first-order attacks), ten seeds
python tools/pooled_pairs.py --pair warm_d005_sel=$D/robust-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9/selection/wv \
  neither_warm_d005_sel=$D/neither-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9/selection/nv \
  --checkpoints 20 30 40 50 60 70 final --figure $D/warm-d005-sel-seeds5-9/fig_checkpoints_validation.png
# (7) ten seeds, seed by seed: the chosen checkpoints against the same runs' final ones (seeds 0-4: the runs of
#     robust-warm-d005-sel-strongest-100, whose final checkpoints are labelled warm_d005_last)
python tools/pooled_pairs.py --pair warm_d005_sel=$D/robust-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9 \
  warm_d005_last=$D/robust-warm-d005-last-strongest-100,$D/warm-d005-sel-seeds5-9/last@warm_d005
# (8) ten seeds, the KL-term test at the final checkpoint (seeds 0-4: the first training of the same configs,
#     robust-warm-d005-strongest-100 and neither-warm-d005-strongest-100), seed by seed and pooled
python tools/pooled_pairs.py --pair warm_d005=$D/robust-warm-d005-strongest-100,$D/warm-d005-sel-seeds5-9/last \
  neither_warm_d005=$D/neither-warm-d005-strongest-100,$D/warm-d005-sel-seeds5-9/last
python tools/scoreboard.py $D/scoreboard.yaml --only warm_d005 neither_warm_d005
