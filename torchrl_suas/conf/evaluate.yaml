# torchrl-suas evaluate: safety metrics of policies over a grid of corruption rates R (Fig. 3)
# The defaults of the recipe's schema (torchrl_suas.recipes.evaluate.EvalConfig), which validates every value.
# Copy this file, edit it, and run it with: torchrl-suas evaluate --config-dir <dir> --config-name <file>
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
policies:
- nominal
- robust
policy: ''
labels: []
episodes: 50
corruption_probs:
- 0.0
- 0.05
- 0.1
- 0.15
- 0.2
- 0.25
- 0.3
- 0.35
- 0.4
- 0.45
- 0.5
- 0.55
- 0.6
- 0.65
- 0.7
- 0.75
- 0.8
- 0.85
- 0.9
- 0.95
- 1.0
attacks: []
attack: first_order
attack_target: teacher
teacher: nominal
adversaries: []
action_modes: []
greedy: true
max_batch: 1050
eval_seed: 20000
bootstrap_reps: 2000
plot: true
workers: 0
simulator: airspace
backend: local
ray:
  address: ''
  num_cpus_per_task: 1.0
  max_retries: 3
resume: ''
