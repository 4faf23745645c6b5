run_dir: /work/runs/exposure/seed0/eval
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
policies:
- nominal_tuned
- robust_tuned
- robust_warm_d005_sel_tuned
- neither_warm_d005_sel_tuned
policy: ''
labels:
- nominal
- robust
- warm_d005_sel
- neither_warm_d005_sel
episodes: 32
corruption_probs:
- 0.95
attacks:
- first_order@teacher
- first_order@policy_critic
- pgd@policy_critic
- policy_kl@policy_actor
attack: first_order
attack_target: teacher
teacher: nominal_tuned
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 20000
bootstrap_reps: 2000
plot: false
workers: 1
simulator: airspace
backend: local
ray:
  address: ''
  num_cpus_per_task: 1.0
  max_retries: 3
resume: ''
