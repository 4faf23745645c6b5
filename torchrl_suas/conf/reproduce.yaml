# torchrl-suas reproduce: the paper end to end: phase 1, phase 2, ablations, sweeps, figures, report
# The defaults of the recipe's schema (torchrl_suas.recipes.reproduce.ReproduceConfig), which validates every value.
# Copy this file, edit it, and run it with: torchrl-suas reproduce --config-dir <dir> --config-name <file>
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
