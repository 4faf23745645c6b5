#!/bin/bash
# Issue 13 (and the strongest-attack evaluation): does the strongest suite find the worst case? Every headline of
# docs/report-tuned.md takes, per cell, the worst of the four entries of attacks=strongest (all of them gradient
# attacks, three white-box: first_order@teacher, first_order@policy_critic, pgd@policy_critic, policy_kl@policy_actor). A policy whose
# gradients mislead an attacker (gradient masking) would look robust to them and not to gradient-free attacks. Here the
# library's gradient-free attacks meet the best-evidenced procedure (the selected 2x pair, warm_d005_x2_sel and its
# neither control) and its teachers on the traffic of their test sweeps, and join those sweeps (tools/merge_sweeps.py):
#   random_sign   a random vertex of the box (Xi = S + kappa * s, s = +-1): the gradient-free control of first_order,
#                 which moves every entry by kappa too, in the direction -sign(grad V);
#   uniform       noise uniform in the box;
#   drag_off      persistent drag-off (Limitation 1), shared_source: one spoofer shifting every aircraft near it.
# Left out, for cost: gaussian (noise inside the box, as uniform) and the transfer PGD / MAD on the teacher
# (pgd@teacher, policy_kl@teacher; 10 gradient steps each; a screen on seed 1's stage, 100 episodes at R = 0.95 greedy,
# eval seed 5, gave pgd@teacher 0.29 NMAC/episode against first_order@policy_critic's 2.73 on other traffic).
# Written before any sweep of this study (the screen above, at eval seed 5, also gave random_sign 0.17, uniform 0.04,
# drag_off 0.10, shared_source 0.01 and first_order@teacher 0.49 for that one policy, greedy, R = 0.95):
#   questions, training seeds 0-4 (the protocol: 100 episodes per R, greedy and sampled, each seed against its
#   own teacher), for nominal, warm_d005_x2_sel and neither_warm_d005_x2_sel:
#   (1) masking: in any cell with R > 0 does a gradient-free attack cause more NMACs than the suite's strongest entry
#       (per seed, and pooled)? Does the extended suite's strongest entry differ from the suite's anywhere?
#   (2) what the gradient adds: first_order@policy_critic against random_sign at R = 0.95 (and 0.5), per policy,
#       seed by seed (tools/pooled_pairs.py needs one label per procedure, so this reads the per-attack tables of
#       the joined sweeps, command 3);
#   (3) the headline under the extended suite (eight entries): the IQM ratio of warm_d005_x2_sel to nominal at
#       R = 0.95, its low-R cells, P(stage < control), beside the same figures under the suite (tools/headline.py on
#       the joined folders and on the originals).
# Code: the commit that adds this file; one thread per job, two jobs at a time (a two-lane queue over the seeds).
D=docs/results
OUT=$D/extended-suite-seeds0-4
for K in 0 1 2 3 4; do
  S=_seed$K; [ $K = 0 ] && S=
  torchrl-suas evaluate "policies=[nominal_tuned$S,robust_warm_d005_x2_sel_tuned$S,neither_warm_d005_x2_sel_tuned$S]" \
    'labels=[nominal,warm_d005_x2_sel,neither_warm_d005_x2_sel]' teacher=nominal_tuned$S \
    'attacks=[random_sign,uniform,drag_off,shared_source]' 'action_modes=[greedy,sampled]' \
    'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 \
    progress=false plot=false run_dir=gradient-free/seed$K
done
# Copied here: gradient-free/seed<K>/ as $OUT/gradient-free/seed<K>/ (config.yaml, episodes.csv, summary.csv,
# strongest.csv).
# 1. join them with the suite's sweeps of the same traffic (the R = 0 greedy rows of every policy must agree); the
#    suite's sweeps first, so that its first entry (first_order@teacher) stays the one that stands for R = 0
for K in 0 1 2 3 4; do
  python tools/merge_sweeps.py --sweep $D/tuned-strongest-100/seed$K/eval --sweep $D/warm-d005-x2-sel-seeds0-4/seed$K/eval \
    --sweep $D/neither-warm-d005-x2-sel-seeds0-4/seed$K/eval --sweep $OUT/gradient-free/seed$K \
    --policies nominal warm_d005_x2_sel neither_warm_d005_x2_sel --out $OUT/seed$K/eval
  rm $OUT/seed$K/eval/{episodes.json,summary.md}  # as in every committed sweep: episodes.csv holds the rows
done
# 2. the headline under the extended suite, beside the suite's (the same three policies, the same episodes)
python tools/headline.py $OUT --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel --per-seed --power 1
python tools/headline.py $D/tuned-strongest-100 --add $D/warm-d005-x2-sel-seeds0-4 \
  --add $D/neither-warm-d005-x2-sel-seeds0-4 --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel --per-seed --power 1
# 3. per attack over the seeds (questions 1 and 2): every entry at R = 0.5 and 0.95, and first_order@policy_critic -
#    random_sign seed by seed (tools/attack_table.py)
python tools/attack_table.py $OUT --r 0.5 0.95 --minus first_order@policy_critic random_sign
