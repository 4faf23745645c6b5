# torchrl-suas ablate: Fig. 5: train and evaluate the invariance/anchor ablation variants
# The defaults of the recipe's schema (torchrl_suas.recipes.ablate.AblateConfig), which validates every value.
# Copy this file, edit it, and run it with: torchrl-suas ablate --config-dir <dir> --config-name <file>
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
preset: quick
seeds: []
total_agent_transitions: 0
episodes: 0
corruption_probs: []
train: {}
robust_train: {}
train_env: {}
variants: null
workers: 1
pretrained: false
suite: paper
backend: local
ray:
  address: ''
  num_cpus_per_task: 1.0
  max_retries: 3
selection: {}
teacher: ''
full: ''
