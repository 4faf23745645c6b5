#!/bin/bash
# Issue 13: the weight average (SWA) of the last half of each run's checkpoints, against every checkpoint of the
# same run on the selection's validation traffic (eval seeds 70000 + 1000 K, 16 episodes at R = 0 and 0.95, greedy
# and sampled, the two first-order attacks). Code 737b34b. Runs (checkpoint_every=10), K = 0..4:
#   wv-seed$K   the warm-start stage retrained (robust_warm_d005_sel_tuned's runs), adversary: the teacher's critic
#   nv-seed$K   its neither control (neither_warm_d005_sel_tuned's runs)
#   pc-seed$K   the warm-start stage trained against its own critic (robust_warm_d005_pc_sel_tuned's runs)
#   npc-seed$K  its neither control (neither_warm_d005_pc_tuned's and neither_warm_d005_pc_sel_tuned's runs)
for K in 0 1 2 3 4; do
  for F in wv nv pc npc; do
    python tools/average_checkpoints.py --run $F-seed$K --fraction 0.5 --out swa/$F-seed$K.pt
  done
  TEACHER=nominal_tuned_seed$K; [ $K = 0 ] && TEACHER=nominal_tuned
  torchrl-suas evaluate "policies=[swa/wv-seed$K.pt,swa/nv-seed$K.pt,swa/pc-seed$K.pt,swa/npc-seed$K.pt]" \
    'labels=[wv_swa,nv_swa,pc_swa,npc_swa]' 'corruption_probs=[0.0,0.95]' \
    'attacks=[first_order@teacher,first_order@policy_critic]' 'action_modes=[greedy,sampled]' episodes=16 \
    eval_seed=$((70000 + 1000 * K)) teacher=$TEACHER workers=1 threads=1 plot=false progress=false \
    run_dir=seed$K/validation
done
# the tables of docs/training-dynamics.md ("Averaging the weights of the tail"): scores.md
R=docs/results
{ for P in "wv robust-warm-d005-sel" "nv neither-warm-d005-sel" "pc robust-warm-d005-pc-sel" "npc neither-warm-d005-pc-sel"; do
  set -- $P
  for A in "" "--attack first_order@teacher" "--attack first_order@policy_critic"; do
    echo "## $1_swa ${A:-(the strongest attack)}"; echo
    python tools/score_against_checkpoints.py $A --label $1_swa \
      $(for K in 0 1 2 3 4; do echo seed$K=$R/weight-averaging-validation/seed$K/validation,$R/$2-strongest-100/seed$K; done)
    echo
  done
done; } > $R/weight-averaging-validation/scores.md
