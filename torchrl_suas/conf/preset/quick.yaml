# preset=quick: a smoke run, minutes on 2 cores; its numbers are not the paper's
seeds: [0]
total_agent_transitions: 3000
episodes: 2
corruption_probs: [0.0, 0.5, 1.0]
train: {num_envs: 4, rollout_steps: 50}
train_env: {horizon: 200}
eval_env: {horizon: 300}
