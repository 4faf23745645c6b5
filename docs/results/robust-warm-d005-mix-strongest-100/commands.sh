#!/bin/bash
# Issue 13: the warm-start stage (robust_warm_d005: the tuned robust stage from the teacher's weights, warm_start=true,
# env.lambda_delay=0.005, 1x budget) trained against a mixed-strategy adversary over the whole strongest suite (ours):
# attack=mixed with attack_mix = the four entries of attacks=strongest, so at every step each aircraft's Xi comes from
# one entry drawn uniformly (first_order@teacher, the paper's; first_order@policy_critic and pgd@policy_critic on the
# critic being trained; policy_kl@policy_actor, the MAD attack on the actor being trained), and eq:inv_kl is measured
# at that Xi. Code 23aa010, one thread, two runs at a time. Each run's config is that of the MAD-adversary run
# wk-seed<K> (docs/results/robust-warm-d005-mad-strongest-100) with the adversary changed, itself the config of the
# teacher-critic run wv-seed<K> (label warm_d005_last) with the adversary changed: the three stages differ only in it.
# The config of run K is the "config" entry of torchrl_suas/pretrained/robust_warm_d005_mad_tuned[_seed<K>].json with
# run_dir, attack, attack_target and attack_mix changed (written to cfg/seed<K>/config.yaml):
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir cfg/seed$K --config-name config
done
# equivalently, from the tuned preset's run folder of seed K:
#   torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config warm_start=true \
#     env.lambda_delay=0.005 checkpoint_every=10 attack=mixed \
#     'attack_mix=[first_order@teacher,first_order@policy_critic,pgd@policy_critic,policy_kl@policy_actor]' run_dir=wm-seed$K
# The final checkpoints, shipped as robust_warm_d005_mix_tuned (seed 0) and robust_warm_d005_mix_tuned_seed<k>,
# under the issue's protocol on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[wm-seed$K/checkpoints/final.pt]" 'labels=[warm_d005_mix]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# against the teacher-critic runs stopped at their end (the matched pair), and against the MAD and own-critic stages:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
  --add docs/results/robust-warm-d005-last-strongest-100 --add docs/results/robust-warm-d005-pc-strongest-100 \
  --add docs/results/robust-warm-d005-mad-strongest-100 --add docs/results/robust-warm-d005-mix-strongest-100 \
  --robust warm_d005_mix --vs warm_d005_last --per-seed --power 1 \
  --figure docs/results/robust-warm-d005-mix-strongest-100/fig_strongest.png
for VS in warm_d005_mad warm_d005_pc; do
  python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
    --add docs/results/robust-warm-d005-last-strongest-100 --add docs/results/robust-warm-d005-pc-strongest-100 \
    --add docs/results/robust-warm-d005-mad-strongest-100 --add docs/results/robust-warm-d005-mix-strongest-100 \
    --robust warm_d005_mix --vs $VS
done
# each attack of the suite alone at R = 0.95 (mean over the five seeds' 100-episode means), this stage beside the
# single-adversary stages and its neither control:
python - <<'PY'
import csv, collections
for folder in ("robust-warm-d005-mix-strongest-100", "robust-warm-d005-mad-strongest-100",
               "robust-warm-d005-pc-strongest-100", "robust-warm-d005-last-strongest-100",
               "neither-warm-d005-mix-strongest-100"):
    cells = collections.defaultdict(list)
    for k in range(5):
        for row in csv.DictReader(open(f"docs/results/{folder}/seed{k}/eval/summary.csv")):
            if row["R"] == "0.95" and row["attack"] != "strongest":
                cells[(row["action_mode"], row["attack"])].append(float(row["nmac_events_mean"]))
    for (mode, attack), means in sorted(cells.items()):
        print(folder, mode, attack, f"{sum(means) / len(means):.2f}", len(means))
PY
# the logged invariance KL and the gradient share of loss_inv through the shared encoder (run folders wm-seed<K>):
python - <<'PY'
import csv, statistics
def log(run, key):
    return [float(row[1]) for row in csv.reader(open(f"{run}/logs/robust/scalars/{key}.csv"))]
for k in range(5):
    run = f"wm-seed{k}"
    kl = log(run, "loss/kl_inv")
    share = statistics.mean(log(run, "grad/loss_inv/encoder")[-20:]) / statistics.mean(log(run, "grad/loss_objective/encoder")[-20:])
    print(run, f"kl_inv first {kl[0]:.3f}", f"last 10 {statistics.mean(kl[-10:]):.3f}", f"grad share {share:.4f}",
          f"cpu_s {log(run, 'time/cpu_s')[-1]:.0f}")
PY
# the cost of the compact mixture (attack_mix_compact=true, code 0ae60a3): per collection step, alone on the machine,
python bench/mixture_cost.py
python bench/mixture_cost.py --env-batch 64
# per run, and a five-seed replication of this stage with the option: docs/results/robust-warm-d005-mix-compact-strongest-100
