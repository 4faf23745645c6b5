# torchrl-suas adversary: a learned adversary (PA-AD director) of a trained policy, for pa_ad@adversary
# The defaults of the recipe's schema (torchrl_suas.recipes.adversary.AdversaryConfig), which validates every value.
# Copy this file, edit it, and run it with: torchrl-suas adversary --config-dir <dir> --config-name <file>
run_dir: ''
overwrite: false
seed: 0
device: cpu
threads: 0
progress: true
env: {}
logger:
  backend: csv
  project: torchrl-suas
  wandb_mode: offline
total_agent_transitions: 2000000
max_iterations: 0
num_envs: 16
rollout_steps: 100
collector_workers: 1
collector:
  backend: local
  num_collectors: 1
  num_cpus: 1.0
epochs: 8
minibatch_size: 1024
lr: 0.00025
gamma: 0.99
lmbda: 0.95
clip_epsilon: 0.2
critic_coeff: 0.5
entropy_coeff: 0.01
loss_critic_type: l2
max_grad_norm: 1.0
entropy_schedule: constant
lr_schedule: constant
normalize_advantage: true
value_norm: true
value_norm_decay: 0.9
model: {}
checkpoint_every: 0
resume: ''
fork: false
victim: ''
victim_mode: sampled
corruption_prob: 1.0
kappa_dg: 60.0
attack_steps: 5
