#!/bin/bash
# Issue 13: the KL-term test of the mixed-adversary stage with both sides selected by the rule and on the validation
# traffic of docs/results/robust-warm-d005-sel-strongest-100. The stage with the KL terms is the compact-mixture
# replication (docs/results/robust-warm-d005-mix-compact-strongest-100, runs wmc-seed<K>, code 0ae60a3; its folder
# robust-warm-d005-mix-compact-sel-strongest-100 has its selections and test sweeps). Its neither control was trained
# here: cfg/seed<K>/config.yaml is that stage's config of seed K with lambda_inv = lambda_anchor = 0 and run_dir
# nmc-seed<K>, which is the shipped neither_warm_d005_mix_tuned[_seed<K>] config with attack_mix_compact: true.
# Code 5ff05dd trained, selected and evaluated; one thread, two or three jobs at a time. Not shipped. Per training seed K:
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas robust --config-dir cfg/seed$K --config-name config
  # for each side: select on validation traffic (eval seeds 70000 + 1000 K .. + 31, which the test sweep never
  # meets; the last line printed is the chosen checkpoint), then evaluate the chosen checkpoint under the issue's
  # protocol, on the traffic of tuned-strongest-100
  for SIDE in "wmc warm_d005_mix_compact_sel ../robust-warm-d005-mix-compact-sel-strongest-100" \
              "nmc neither_warm_d005_mix_compact_sel ."; do
    set -- $SIDE
    CHOSEN=$(python tools/select_checkpoint.py --run $1-seed$K --teacher $TEACHER --eval-seed $((70000 + 1000 * K)) \
      --episodes 16 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
      --out sel/$1-seed$K | tail -1)
    torchrl-suas evaluate "policies=[$CHOSEN]" "labels=[$2]" teacher=$TEACHER attacks=strongest \
      'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
      eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=$3/seed$K/eval
  done
done
# seed<K>/selection.md, selection.csv and validation/ of each folder: that side's validation sweep (from sel/<run>)
# the KL-term test with both sides selected:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-mix-compact-sel-strongest-100 \
  --add docs/results/neither-warm-d005-mix-compact-sel-strongest-100 --add docs/results/robust-warm-d005-mix-compact-strongest-100 \
  --robust warm_d005_mix_compact_sel --vs neither_warm_d005_mix_compact_sel --vs warm_d005_mix_compact --per-seed --power 1
# A second held-out set (code f7e7c08): every checkpoint of both sides' runs on traffic that neither the validation nor
# the test sweep meets (eval seeds 90000 + 1000 K .. + 63: 32 episodes at R = 0 and 0.95), the same two attacks;
# seed<K>/heldout/ of each folder:
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  for SIDE in "wmc ../robust-warm-d005-mix-compact-sel-strongest-100" "nmc ."; do
    set -- $SIDE
    python tools/select_checkpoint.py --run $1-seed$K --teacher $TEACHER --eval-seed $((90000 + 1000 * K)) \
      --episodes 32 --corruption-probs 0 0.95 --attacks '[first_order@teacher,first_order@policy_critic]' \
      --out $2/seed$K/heldout
  done
done
# the split-half study of the rule and the transfer of each choice to the held-out set, per side:
for R in docs/results/robust-warm-d005-mix-compact-sel-strongest-100 docs/results/neither-warm-d005-mix-compact-sel-strongest-100; do
  python tools/selection_reliability.py --splits 200 --windows 0 1 2 --out $R/selection_reliability.csv \
    $(for K in 0 1 2 3 4; do echo seed$K=$R/seed$K; done) --held-out $(for K in 0 1 2 3 4; do echo seed$K=$R/seed$K/heldout; done) \
    > $R/selection_reliability.md
done
# the KL terms along training on the held-out set: docs/results/kl-pooled/commands.sh
# the report's R = 0.95 figures from these tables (mean of greedy and sampled on the held-out set; the chosen
# checkpoints' greedy validation means):
python - <<'PY'
import csv
for side in ("robust", "neither"):
    folder, rows = f"docs/results/{side}-warm-d005-mix-compact-sel-strongest-100", {"chosen": [], "last": [], "random": [], "best": []}
    val95 = []
    for k in range(5):
        val = list(csv.DictReader(open(f"{folder}/seed{k}/selection.csv")))
        chosen = next(r for r in val if r["chosen"] == "1")
        val95.append(float(chosen["nmac/greedy/R=0.95"]))
        held = {r["iteration"]: (float(r["nmac/greedy/R=0.95"]) + float(r["nmac/sampled/R=0.95"])) / 2
                for r in csv.DictReader(open(f"{folder}/seed{k}/heldout/selection.csv"))}
        last = max(held, key=int)
        for key, value in (("chosen", held[chosen["iteration"]]), ("last", held[last]),
                           ("random", sum(held.values()) / len(held)), ("best", min(held.values()))):
            rows[key].append(value)
        print(f"{side} seed {k}: chosen {chosen['iteration']} {held[chosen['iteration']]:.2f}, last {held[last]:.2f}, "
              f"best {min(held.values()):.2f} at {min(held, key=held.get)}")
    print(side, {key: round(sum(v) / 5, 2) for key, v in rows.items()}, "validation, greedy:", round(sum(val95) / 5, 2))
PY
