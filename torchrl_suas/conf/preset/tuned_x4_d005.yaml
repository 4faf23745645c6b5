# preset=tuned_x4_d005 (ours, docs/report-tuned.md): the tuned preset with its phase-2 stages (robust,
# neither) at 4x the budget and the delay term env.lambda_delay = 0.005 (ours, an efficiency term beside
# eq:reward); phase 1 is the tuned preset's (its teachers are nominal_tuned*), and no evaluation metric
# includes the term
seeds: [0, 1, 2, 3, 4]
total_agent_transitions: 2000000
episodes: 100
corruption_probs: [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0]
train: {entropy_coeff: 0.01}
train_env: {}
eval_env: {}
variants: [neither]
robust_train: {total_agent_transitions: 8000000, env: {lambda_delay: 0.005}}
shipped: {nominal: _tuned, robust: _x4_d005_tuned, neither: _x4_d005_tuned}
