#!/bin/bash
# Issue 13: the KL-term test pooled over every matched pair. Each pair is a phase-2 stage and its neither control
# (the same configs with lambda_inv = lambda_anchor = 0: adversarial PPO alone), both at their final checkpoints,
# five training seeds each, evaluated under the protocol on the same traffic (each folder's commands.sh).
# tools/pooled_pairs.py pools the per-seed strongest-attack means (seed<k>/eval/strongest.csv): a crossed bootstrap
# over pairs and training seeds and a sign-flip test (torchrl_suas.analysis.stats.pooled_difference). Code fa38fd6.
D=docs/results
# the six pairs trained before the mixed adversary
SIX=(
  --pair robust=$D/tuned-strongest-100 neither=$D/tuned-strongest-100
  --pair x4_d005=$D/robust-x4-d005-strongest-100,$D/delay-screen-seed2/d005 neither_x4_d005=$D/neither-x4-d005-strongest-100
  --pair warm_d005=$D/robust-warm-d005-strongest-100 neither_warm_d005=$D/neither-warm-d005-strongest-100
  --pair warm_d005_pc=$D/robust-warm-d005-pc-strongest-100 neither_warm_d005_pc=$D/neither-warm-d005-pc-strongest-100
  --pair warm_d005_lra=$D/robust-warm-d005-lra-strongest-100 neither_warm_d005_lra=$D/neither-warm-d005-lra-strongest-100
  --pair warm_d005_mad=$D/robust-warm-d005-mad-strongest-100 neither_warm_d005_mad=$D/neither-warm-d005-mad-strongest-100
)
# the seven: the six and the mixed adversary's pair
SEVEN=("${SIX[@]}"
  --pair warm_d005_mix=$D/robust-warm-d005-mix-strongest-100 neither_warm_d005_mix=$D/neither-warm-d005-mix-strongest-100
)
python tools/pooled_pairs.py "${SEVEN[@]}" \
  --leave-one-out 0.95 > $D/kl-pooled/final.md
python tools/pooled_pairs.py "${SIX[@]}" > $D/kl-pooled/final-without-mix.md
# the seven and the 1.5x-box pair's final checkpoints (docs/results/neither-warm-d005-k15-sel-strongest-100/last)
python tools/pooled_pairs.py "${SEVEN[@]}" \
  --pair warm_d005_k15=$D/warm-d005-k15-sel-strongest-100/last neither_warm_d005_k15=$D/neither-warm-d005-k15-sel-strongest-100/last \
  --leave-one-out 0.95 > $D/kl-pooled/final-with-k15.md
# the seven and the mixed-adversary pair retrained (the compact replication and its control's last checkpoints)
python tools/pooled_pairs.py "${SEVEN[@]}" \
  --pair warm_d005_mix_compact=$D/robust-warm-d005-mix-compact-strongest-100 \
  neither_warm_d005_mix_compact=$D/neither-warm-d005-mix-compact-strongest-100 \
  --leave-one-out 0.95 > $D/kl-pooled/final-with-mix-replicate.md
# both sides stopped at their safest checkpoint on validation traffic (the three selected pairs; without the last
# --pair and --leave-one-out it gives the two pairs selected before the mixed adversary's)
SEL=(
  --pair warm_d005_sel=$D/robust-warm-d005-sel-strongest-100 neither_warm_d005_sel=$D/neither-warm-d005-sel-strongest-100
  --pair warm_d005_pc_sel=$D/robust-warm-d005-pc-sel-strongest-100 neither_warm_d005_pc_sel=$D/neither-warm-d005-pc-sel-strongest-100
  --pair warm_d005_mix_compact_sel=$D/robust-warm-d005-mix-compact-sel-strongest-100
  neither_warm_d005_mix_compact_sel=$D/neither-warm-d005-mix-compact-sel-strongest-100
)
python tools/pooled_pairs.py "${SEL[@]}" --leave-one-out 0.95 > $D/kl-pooled/selected.md
# the four selected pairs: the three and the 1.5x-box pair (docs/results/neither-warm-d005-k15-sel-strongest-100)
K15_SEL=(--pair warm_d005_k15_sel=$D/warm-d005-k15-sel-strongest-100
  neither_warm_d005_k15_sel=$D/neither-warm-d005-k15-sel-strongest-100)
python tools/pooled_pairs.py "${SEL[@]}" "${K15_SEL[@]}" --leave-one-out 0.95 > $D/kl-pooled/selected-with-k15.md
# the five selected pairs: the four and the 2x pair (docs/results/neither-warm-d005-x2-sel-seeds0-4)
X2_SEL=(--pair warm_d005_x2_sel=$D/warm-d005-x2-sel-seeds0-4 neither_warm_d005_x2_sel=$D/neither-warm-d005-x2-sel-seeds0-4)
python tools/pooled_pairs.py "${SEL[@]}" "${K15_SEL[@]}" "${X2_SEL[@]}" --leave-one-out 0.95 > $D/kl-pooled/selected-with-x2.md
# when in training: the same runs' checkpoint sweeps on validation traffic (seed<k>/validation, 16 episodes per cell,
# the two first-order attacks), every checkpoint that all 30 runs have
python tools/pooled_pairs.py "${SEL[@]}" --checkpoints 20 30 40 50 60 70 final \
  --figure $D/kl-pooled/fig_checkpoints_validation.png > $D/kl-pooled/checkpoints-validation.md
# the same for the mixed-adversary pair alone on its second held-out set (seed<k>/heldout, 32 episodes per cell)
python tools/pooled_pairs.py --pair warm_d005_mix_compact_sel=$D/robust-warm-d005-mix-compact-sel-strongest-100 \
  neither_warm_d005_mix_compact_sel=$D/neither-warm-d005-mix-compact-sel-strongest-100 \
  --checkpoints 10 20 30 40 50 60 70 final --sweep heldout/validation \
  --figure $D/kl-pooled/fig_checkpoints_heldout_mix.png > $D/kl-pooled/checkpoints-heldout-mix.md
# ten training seeds (0-9; seeds 5-9 at 50 episodes per R, each seed's whole sweep): the pairs trained on all ten.
# At the final checkpoints: the tuned preset, the warm-start pair and the 1.5x-box pair (seeds 5-9 of the last two:
# the selection runs' final checkpoints)
python tools/pooled_pairs.py --pair robust=$D/tuned-strongest-100,$D/tuned-seeds5-9 neither=$D/tuned-strongest-100,$D/tuned-seeds5-9 \
  --pair warm_d005=$D/robust-warm-d005-strongest-100,$D/warm-d005-sel-seeds5-9/last \
  neither_warm_d005=$D/neither-warm-d005-strongest-100,$D/warm-d005-sel-seeds5-9/last \
  --pair warm_d005_k15=$D/warm-d005-k15-sel-strongest-100/last,$D/warm-d005-k15-sel-seeds5-9/last \
  neither_warm_d005_k15=$D/neither-warm-d005-k15-sel-strongest-100/last,$D/warm-d005-k15-sel-seeds5-9/last \
  --leave-one-out 0.95 > $D/kl-pooled/final-ten-seeds.md
# both sides selected: the warm-start pair and the 1.5x-box pair
TEN_SEL=(
  --pair warm_d005_sel=$D/robust-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9
  neither_warm_d005_sel=$D/neither-warm-d005-sel-strongest-100,$D/warm-d005-sel-seeds5-9
  --pair warm_d005_k15_sel=$D/warm-d005-k15-sel-strongest-100,$D/warm-d005-k15-sel-seeds5-9
  neither_warm_d005_k15_sel=$D/neither-warm-d005-k15-sel-strongest-100,$D/warm-d005-k15-sel-seeds5-9
)
python tools/pooled_pairs.py "${TEN_SEL[@]}" --leave-one-out 0.95 > $D/kl-pooled/selected-ten-seeds.md
# the three pairs selected on ten training seeds: the two and the 2x pair (docs/results/warm-d005-x2-sel-seeds5-9)
python tools/pooled_pairs.py "${TEN_SEL[@]}" \
  --pair warm_d005_x2_sel=$D/warm-d005-x2-sel-seeds0-4,$D/warm-d005-x2-sel-seeds5-9 \
  neither_warm_d005_x2_sel=$D/neither-warm-d005-x2-sel-seeds0-4,$D/warm-d005-x2-sel-seeds5-9 \
  --leave-one-out 0.95 > $D/kl-pooled/selected-ten-seeds-with-x2.md
