# preset=paper: the paper's budgets (Section IV): 2e6 agent-transitions per phase, 100 episodes per R,
# the R grid 0, 0.05, ..., 1 of Sec. IV-B
seeds: [0, 1, 2]
total_agent_transitions: 2000000
episodes: 100
corruption_probs: [0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0]
train: {}
train_env: {}
eval_env: {}
