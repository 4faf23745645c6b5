run_dir: /work/runs/factors/eval-p1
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
- p1_base
- p1_novaluenorm
- p1_noadvnorm
- p1_sepcritic
- p1_linear0.1
- p1_budget4e6
policy: ''
labels:
- nominal_tuned
- base
- novaluenorm
- noadvnorm
- sepcritic
- linear0.1
- budget4e6
episodes: 32
corruption_probs:
- 0
- 0.35
attacks:
- first_order@policy_critic
attack: first_order
attack_target: teacher
teacher: nominal
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 20000
bootstrap_reps: 2000
plot: true
workers: 1
simulator: airspace
backend: local
ray:
  address: ''
  num_cpus_per_task: 1.0
  max_retries: 3
