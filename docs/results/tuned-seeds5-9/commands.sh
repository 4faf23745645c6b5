#!/bin/bash
# Issue 13: the tuned preset (nominal, robust, neither) trained for five more training seeds, 5-9, to
# ask with ten seeds what five could not settle. The configs are those of
# `reproduce preset=tuned 'seeds=[k]'` (the shipped json of every seed 0-4 records them), one torch
# thread, plus checkpoint_every=10 (a checkpoint every 10 iterations; it changes no update). Code
# 82e742a, two to four jobs at a time on the two cores. Shipped as nominal_tuned_seed<K>,
# robust_tuned_seed<K>, neither_tuned_seed<K> (tools/ship_policy.py; the same weights).
# Each seed's sweep: the protocol (strongest-attack suite, greedy and sampled, the grid
# {0, 0.15, 0.35, 0.5, 0.95}, eval seed 20000 + 1000 K as for seeds 0-4) at 50 episodes per R
# instead of 100: the spread that decides these comparisons is across training seeds. The tables
# pool them with the first 50 episodes of seeds 0-4 (headline.py --episodes 50).
for K in 5 6 7 8 9; do
  S=runs/ts/seed$K
  torchrl-suas train run_dir=$S/nominal seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10
  torchrl-suas robust run_dir=$S/robust seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 \
    teacher=$S/nominal/checkpoints/final.pt
  torchrl-suas robust run_dir=$S/neither seed=$K threads=1 progress=false entropy_coeff=0.01 checkpoint_every=10 \
    teacher=$S/nominal/checkpoints/final.pt lambda_inv=0 lambda_anchor=0
  # run on the run folders' final checkpoints; the shipped names give the same sweep
  torchrl-suas evaluate "policies=[nominal_tuned_seed$K,robust_tuned_seed$K,neither_tuned_seed$K]" \
    'labels=[nominal,robust,neither]' teacher=nominal_tuned_seed$K attacks=strongest \
    'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=50 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# (copied into seed<K>/eval: config.yaml, episodes.csv, improvement.csv, strongest.csv, summary.csv)
# Seed 9's sweep was stopped part-way and continued with `resume=seed9/eval workers=2` (a resumed sweep
# gives the episodes of an uninterrupted one: tests/test_evaluate.py).

# the tables of report-tuned.md, "More training seeds for the tuned preset":
# (1) the new seeds alone, a replication of the five-seed study on new seeds
python tools/headline.py docs/results/tuned-seeds5-9 --vs neither --per-seed --power 1
# (2) seeds 0-4 on the first 50 episodes of each cell, to compare like with like
python tools/headline.py docs/results/tuned-strongest-100 --episodes 50 --vs neither --power 1
# (3) every seed pooled, the first 50 episodes of each cell, and its figure
python tools/headline.py docs/results/tuned-strongest-100 docs/results/tuned-seeds5-9 --episodes 50 --vs neither \
  --power 1 --figure docs/results/tuned-seeds5-9/fig_strongest_all_seeds.png
# (4) robust - neither seed by seed (each seed's whole sweep: 100 episodes for seeds 0-4, 50 after)
python tools/pooled_pairs.py --pair robust=docs/results/tuned-strongest-100,docs/results/tuned-seeds5-9 \
  neither=docs/results/tuned-strongest-100,docs/results/tuned-seeds5-9
python tools/pooled_pairs.py --pair robust=docs/results/tuned-strongest-100,docs/results/tuned-seeds5-9 \
  nominal=docs/results/tuned-strongest-100,docs/results/tuned-seeds5-9
