# preset=tuned_warm_d005_sel (ours, docs/report-tuned.md, "Checkpoint selection on validation traffic"):
# the tuned preset with its phase-2 stages (robust, neither) warm-started from the teacher's weights,
# the delay term env.lambda_delay = 0.005 (ours, an efficiency term beside eq:reward; no evaluation
# metric includes it) and a checkpoint every 10 iterations, each stage's checkpoint chosen on
# validation traffic (the rule of torchrl_suas.evaluation.selection with the defaults of
# SELECTION_DEFAULTS); phase 1 is the tuned preset's (its teachers are nominal_tuned*). The shipped
# policies are the selected runs of that section (training seeds 0-9) and this preset's own runs on seeds 10-13.
base: tuned
robust_train: {warm_start: true, checkpoint_every: 10, env: {lambda_delay: 0.005}}
selection: {enabled: true}
shipped: {nominal: _tuned, robust: _warm_d005_sel_tuned, neither: _warm_d005_sel_tuned}
