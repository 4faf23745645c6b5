#!/bin/bash
# Issue 13 and the strongest-attack evaluation: does a learned adversary find more harm than the strongest suite?
# Every headline of docs/report-tuned.md takes, per cell, the worst of attacks=strongest (four gradient attacks that
# each take one to ten local steps against a value or a KL). The extended suite (docs/results/extended-suite-seeds0-4)
# added the library's gradient-free attacks and found none stronger at R >= 0.5. Neither kind learns: a learned
# adversary (ATLA, PA-AD; the robust-RL literature's "optimal" attacker) is trained by RL, from whole episodes, to
# choose which wrong action to induce and when. Here (the adversary recipe, new in this commit's parent):
#   pa_ad@adversary  a director (the Fig. 2 actor-critic on the true state S, trained with PPO against one fixed
#                    victim, rewarded by minus the separation part of eq:reward on the true state) draws a target
#                    action a* per aircraft; a 5-step targeted PGD on the victim's actor, in the evaluation's box,
#                    pushes the victim towards a* (PA-AD's realisation step for a discrete action space).
# One director per (training seed, policy): the selected 2x pair (warm_d005_x2_sel, neither_warm_d005_x2_sel) and
# its teachers (nominal_tuned), seeds 0-4, evaluated on the traffic of their test sweeps and joined with the
# extended suite's sweeps (eight entries) by tools/merge_sweeps.py.
# Director settings (AdversaryConfig defaults): a fresh model, director seed = the training seed, 2e6
# agent-transitions (the phase-2 budget at 1x), c_H = 0.01, the victim sampled in training, R = 1 in training.
# A learned adversary only adds an entry: the strongest over nine entries can only rise. A weak director (too little
# training) is a loose lower bound on the worst case, not evidence of robustness.
# Written before any training of this study (a 3-iteration timing run only: about 240 us of CPU per
# agent-transition, about 8 CPU-minutes per director):
#   questions, seeds 0-4, 100 episodes per R, greedy and sampled, each seed against its own teacher:
#   (1) does pa_ad@adversary cause more NMACs/episode than the suite's strongest entry, and than the eight-entry
#       strongest, in any (seed, policy, mode, R > 0) cell? Pooled over seeds, per policy, at each R;
#   (2) the headline under nine entries: the IQM ratio of warm_d005_x2_sel to nominal at R = 0.95, its low-R cells,
#       P(stage < control) at R = 0.5 and 0.95, agreement of the modes;
#   (3) pa_ad@adversary against first_order@policy_critic (the suite's strongest at R = 0.95) per policy, seed by
#       seed: does a learned adversary add harm beyond the one-step white-box attack, and does it change the
#       stage's standing against its control?
# Code: the commit that adds this file; one thread per job, two jobs at a time (a two-lane queue).
D=docs/results
OUT=$D/learned-adversary-seeds0-4
for K in 0 1 2 3 4; do
  S=_seed$K; [ $K = 0 ] && S=
  for P in warm_d005_x2_sel:robust_warm_d005_x2_sel_tuned neither_warm_d005_x2_sel:neither_warm_d005_x2_sel_tuned \
           nominal:nominal_tuned; do
    L=${P%%:*}; V=${P#*:}$S
    torchrl-suas adversary victim=$V seed=$K threads=1 progress=false run_dir=adv/$L-seed$K
    python tools/strip_checkpoint.py adv/$L-seed$K $OUT/directors/$L-seed$K.pt
  done
  torchrl-suas evaluate "policies=[nominal_tuned$S,robust_warm_d005_x2_sel_tuned$S,neither_warm_d005_x2_sel_tuned$S]" \
    'labels=[nominal,warm_d005_x2_sel,neither_warm_d005_x2_sel]' teacher=nominal_tuned$S \
    "adversaries=[$OUT/directors/nominal-seed$K.pt,$OUT/directors/warm_d005_x2_sel-seed$K.pt,$OUT/directors/neither_warm_d005_x2_sel-seed$K.pt]" \
    'attacks=[pa_ad@adversary]' 'action_modes=[greedy,sampled]' \
    'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 \
    progress=false plot=false run_dir=learned/seed$K
done
# Copied here: learned/seed<K>/ as $OUT/learned/seed<K>/ (config.yaml, episodes.csv, summary.csv, strongest.csv),
# and each director's training curves (adv/<label>-seed<K>/logs/adversary/scalars/train/{reward,nmac_per_1k_agent_steps}.csv)
# as $OUT/directors/<label>-seed<K>.{reward,nmac}.csv; the CPU time is in each director's counters.
# 1. join them with the extended suite's joined sweeps (eight entries; the same traffic, checked)
for K in 0 1 2 3 4; do
  python tools/merge_sweeps.py --sweep $D/extended-suite-seeds0-4/seed$K/eval --sweep $OUT/learned/seed$K \
    --policies nominal warm_d005_x2_sel neither_warm_d005_x2_sel --out $OUT/seed$K/eval
  rm $OUT/seed$K/eval/{episodes.json,summary.md}
done
# 2. the headline under nine entries (question 2)
python tools/headline.py $OUT --robust warm_d005_x2_sel --vs neither_warm_d005_x2_sel --per-seed --power 1
# 3. per attack over the seeds (questions 1 and 3)
python tools/attack_table.py $OUT --r 0.15 0.35 0.5 0.95 --minus pa_ad@adversary first_order@policy_critic
# 4. Added before any sweep of this study, from the first directors' training curves (the seed-0 directors' NMAC
#    events per 1,000 agent-steps were still rising at the end of the 2e6 budget): a one-seed screen of the
#    director's budget, not part of questions 1-3. The seed-0 stage's director continued from its final
#    checkpoint to 8e6 agent-transitions (4x; a fork, run_dir long/...), evaluated as in the loop above on seed 0's
#    traffic (the stage only), and compared with the 1x director's rows cell by cell.
torchrl-suas adversary victim=robust_warm_d005_x2_sel_tuned seed=0 threads=1 progress=false total_agent_transitions=8000000 \
  run_dir=long/warm_d005_x2_sel-seed0-x4 resume=adv/warm_d005_x2_sel-seed0/checkpoints/final.pt
python tools/strip_checkpoint.py long/warm_d005_x2_sel-seed0-x4 $OUT/directors/warm_d005_x2_sel-seed0-x4.pt
torchrl-suas evaluate "policies=[robust_warm_d005_x2_sel_tuned]" 'labels=[warm_d005_x2_sel]' teacher=nominal_tuned \
  "adversaries=[$OUT/directors/warm_d005_x2_sel-seed0-x4.pt]" 'attacks=[pa_ad@adversary]' 'action_modes=[greedy,sampled]' \
  'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 eval_seed=20000 workers=1 threads=1 progress=false plot=false \
  run_dir=learned-x4/seed0
# 5. (Analysis added after the sweeps.) How far each director's training went, beside the harm it did: the mean
#    NMAC events per 1,000 agent-steps of its first and last 20 training iterations (R = 1, its victim sampled),
#    and pa_ad@adversary's and the suite's strongest mean NMAC/episode at R = 0.95 on the test traffic.
python - <<'PY'
import csv, statistics as st
OUT = "docs/results/learned-adversary-seeds0-4"
suite = ("first_order@teacher", "first_order@policy_critic", "pgd@policy_critic", "policy_kl@policy_actor")
print("| director | training NMAC/1k, first / last 20 iterations | pa_ad@adversary greedy / sampled | suite's strongest |")
print("|---|---|---|---|")
for k in range(5):
    rows = list(csv.DictReader(open(f"{OUT}/seed{k}/eval/summary.csv")))
    mean = {(r["policy"], r["action_mode"], r["attack"]): float(r["nmac_events_mean"]) for r in rows if r["R"] == "0.95"}
    for label in ("nominal", "warm_d005_x2_sel", "neither_warm_d005_x2_sel"):
        v = [float(line.split(",")[1]) for line in open(f"{OUT}/directors/{label}-seed{k}.nmac.csv").read().split()]
        pa = " / ".join(f"{mean[(label, m, 'pa_ad@adversary')]:.2f}" for m in ("greedy", "sampled"))
        best = " / ".join(f"{max(mean[(label, m, a)] for a in suite):.2f}" for m in ("greedy", "sampled"))
        print(f"| {label}, seed {k} | {st.mean(v[:20]):.3f} / {st.mean(v[-20:]):.3f} | {pa} | {best} |")
PY
# 6. (Analysis of command 4.) The seed-0 stage under its 1x and 4x directors, per R and mode (the mean and the
#    evaluation's bootstrap CI of NMAC/episode; the same traffic):
python - <<'PY'
import csv
OUT = "docs/results/learned-adversary-seeds0-4"
rows = lambda p: {(r["R"], r["action_mode"]): r for r in csv.DictReader(open(p)) if r["policy"] == "warm_d005_x2_sel"}
one, four = rows(f"{OUT}/learned/seed0/summary.csv"), rows(f"{OUT}/learned-x4/seed0/summary.csv")
cell = lambda r: f"{float(r['nmac_events_mean']):.2f} [{float(r['nmac_events_ci_lo']):.2f}, {float(r['nmac_events_ci_hi']):.2f}]"
print("| R | mode | 1x director | 4x director |\n|---|---|---|---|")
for key in sorted(four, key=lambda k: (float(k[0]), k[1])):
    print(f"| {key[0]} | {key[1]} | {cell(one[key])} | {cell(four[key])} |")
PY
