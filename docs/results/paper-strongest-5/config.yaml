run_dir: /work/runs/paper-strongest-5
overwrite: false
seed: 0
device: cpu
threads: 1
progress: false
env: {}
logger:
  backend: csv
  project: torchrl-suas
  wandb_mode: offline
preset: paper
seeds:
- 0
- 1
- 2
- 3
- 4
total_agent_transitions: 0
episodes: 0
corruption_probs: []
train: {}
train_env: {}
variants: null
workers: 2
pretrained: true
suite: strongest
backend: local
ray:
  address: ''
  num_cpus_per_task: 1.0
  max_retries: 3
