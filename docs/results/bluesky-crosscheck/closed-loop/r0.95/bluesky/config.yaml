run_dir: /work/main/docs/results/bluesky-crosscheck/closed-loop/r0.95/bluesky
overwrite: true
seed: 0
device: cpu
threads: 1
progress: false
env: {}
logger:
  backend: csv
  project: torchrl-suas
  wandb_mode: offline
policies:
- no_control
- nominal
- robust
policy: ''
labels: []
episodes: 30
corruption_probs:
- 0.95
attacks:
- first_order@teacher
attack: first_order
attack_target: teacher
teacher: nominal
action_modes:
- greedy
greedy: true
max_batch: 1050
eval_seed: 20000
bootstrap_reps: 2000
plot: false
workers: 1
simulator: bluesky
backend: local
ray:
  address: ''
  num_cpus_per_task: 1.0
  max_retries: 3
