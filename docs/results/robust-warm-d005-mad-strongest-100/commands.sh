#!/bin/bash
# Issue 13: the warm-start stage (robust_warm_d005: the tuned robust stage from the teacher's weights, warm_start=true,
# env.lambda_delay=0.005, 1x budget) trained against its own MAD attack (attack=policy_kl attack_target=policy_actor,
# ours): at every collection a 10-step PGD maximises KL(pi_theta(.|S) || pi_theta(.|Xi)) over Omega(S) on the actor
# being trained, so the rollouts are corrupted by that Xi (with probability R) and eq:inv_kl is SA-PPO's
# state-adversarial regulariser. Code e38aef3, one thread, two to four runs at a time. Each run's config is that of the
# retrained warm-start run wv-seed<K> (docs/results/robust-warm-d005-last-strongest-100; checkpoint_every=10) with the
# adversary changed: the matched pair of the teacher-critic stage stopped at its end (label warm_d005_last).
for K in 0 1 2 3 4; do
  torchrl-suas robust --config-dir <tuned seed K run>/seedK/robust --config-name config warm_start=true \
    env.lambda_delay=0.005 checkpoint_every=10 attack=policy_kl attack_target=policy_actor run_dir=wk-seed$K
done
# The final checkpoints, shipped as robust_warm_d005_mad_tuned (seed 0) and robust_warm_d005_mad_tuned_seed<k>,
# under the issue's protocol on the traffic of docs/results/tuned-strongest-100:
for K in 0 1 2 3 4; do
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[wk-seed$K/checkpoints/final.pt]" 'labels=[warm_d005_mad]' teacher=$TEACHER \
    attacks=strongest 'action_modes=[greedy,sampled]' 'corruption_probs=[0,0.15,0.35,0.5,0.95]' episodes=100 \
    eval_seed=$((20000 + 1000 * K)) workers=1 threads=1 progress=false run_dir=seed$K/eval
done
# against the teacher-critic runs stopped at their end (the matched pair), and against the own-critic stage:
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
  --add docs/results/robust-warm-d005-last-strongest-100 --add docs/results/robust-warm-d005-pc-strongest-100 \
  --add docs/results/robust-warm-d005-mad-strongest-100 \
  --robust warm_d005_mad --vs warm_d005_last --per-seed --power 1 \
  --figure docs/results/robust-warm-d005-mad-strongest-100/fig_strongest.png
python tools/headline.py docs/results/tuned-strongest-100 --add docs/results/robust-warm-d005-sel-strongest-100 \
  --add docs/results/robust-warm-d005-last-strongest-100 --add docs/results/robust-warm-d005-pc-strongest-100 \
  --add docs/results/robust-warm-d005-mad-strongest-100 --robust warm_d005_mad --vs warm_d005_pc
# each attack of the suite alone at R = 0.95 (mean over the five seeds' 100-episode means), this stage beside its pair:
python - <<'PY'
import csv, collections
for folder in ("robust-warm-d005-mad-strongest-100", "robust-warm-d005-last-strongest-100"):
    cells = collections.defaultdict(list)
    for k in range(5):
        for row in csv.DictReader(open(f"docs/results/{folder}/seed{k}/eval/summary.csv")):
            if row["R"] == "0.95" and row["attack"] != "strongest":
                cells[(row["action_mode"], row["attack"])].append(float(row["nmac_events_mean"]))
    for (mode, attack), means in sorted(cells.items()):
        print(folder, mode, attack, f"{sum(means) / len(means):.2f}", len(means))
PY
# the logged invariance KL and the gradient share of loss_inv through the shared encoder (run folders of the trainings
# above, wk-seed<K>, beside the teacher-critic runs wv-seed<K>):
python - <<'PY'
import csv, statistics
def log(run, key):
    return [float(row[1]) for row in csv.reader(open(f"{run}/logs/robust/scalars/{key}.csv"))]
for stage in ("wv", "wk"):
    for k in range(5):
        run = f"{stage}-seed{k}"
        kl = log(run, "loss/kl_inv")
        share = statistics.mean(log(run, "grad/loss_inv/encoder")[-20:]) / statistics.mean(log(run, "grad/loss_objective/encoder")[-20:])
        print(run, f"kl_inv first {kl[0]:.3f}", f"last 10 {statistics.mean(kl[-10:]):.3f}", f"grad share {share:.4f}")
PY
