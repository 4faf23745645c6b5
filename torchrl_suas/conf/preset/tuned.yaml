# preset=tuned (ours, from docs/training-dynamics.md): the paper preset with c_H = 0.01 in both phases
# (the paper's c_H = 0.1 keeps every policy near uniform); nominal, robust and adversarial PPO alone
seeds: [0, 1, 2, 3, 4]
total_agent_transitions: 2000000
episodes: 100
corruption_probs: [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0]
train: {entropy_coeff: 0.01}
train_env: {}
eval_env: {}
variants: [neither]
shipped: _tuned
