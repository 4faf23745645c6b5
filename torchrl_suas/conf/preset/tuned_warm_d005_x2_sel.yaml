# preset=tuned_warm_d005_x2_sel (ours, docs/report-tuned.md, "The 2x pair on ten training seeds"): the preset
# tuned_warm_d005_sel with its phase-2 stages (robust, neither) at twice the budget (4e6 agent-transitions),
# so with 17 candidate checkpoints per stage instead of 9. Phase 1 is the tuned preset's (its teachers are
# nominal_tuned*). The shipped policies are that section's selected runs (training seeds 0-9, and the held-out
# seeds 10-13 of docs/results/warm-d005-x2-sel-seeds10-13), trained by `robust` and selected by
# tools/select_checkpoint.py with this preset's configs and selection rule, and seed 14 with its teacher, trained
# and selected by `reproduce preset=tuned_warm_d005_x2_sel` (docs/results/tuned-warm-d005-x2-sel-seed14).
base: tuned_warm_d005_sel
robust_train: {total_agent_transitions: 4000000}
shipped: {nominal: _tuned, robust: _warm_d005_x2_sel_tuned, neither: _warm_d005_x2_sel_tuned}
