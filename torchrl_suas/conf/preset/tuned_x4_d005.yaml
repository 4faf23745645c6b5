# preset=tuned_x4_d005 (ours, docs/report-tuned.md): the tuned preset with its phase-2 stages (robust,
# neither) at 4x the budget and the delay term env.lambda_delay = 0.005 (ours, an efficiency term beside
# eq:reward); phase 1 is the tuned preset's (its teachers are nominal_tuned*), and no evaluation metric
# includes the term
base: tuned
robust_train: {total_agent_transitions: 8000000, env: {lambda_delay: 0.005}}
shipped: {nominal: _tuned, robust: _x4_d005_tuned, neither: _x4_d005_tuned}
