run_dir: sel/ks-seed6/validation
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
- ks-seed6/checkpoints/iter_000010.pt
- ks-seed6/checkpoints/iter_000020.pt
- ks-seed6/checkpoints/iter_000030.pt
- ks-seed6/checkpoints/iter_000040.pt
- ks-seed6/checkpoints/iter_000050.pt
- ks-seed6/checkpoints/iter_000060.pt
- ks-seed6/checkpoints/iter_000070.pt
- ks-seed6/checkpoints/final.pt
policy: ''
labels:
- it10
- it20
- it30
- it40
- it50
- it60
- it70
- it80
episodes: 16
corruption_probs:
- 0.0
- 0.95
attacks:
- first_order@teacher
- first_order@policy_critic
attack: first_order
attack_target: teacher
teacher: nominal_tuned_seed6
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 76000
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
