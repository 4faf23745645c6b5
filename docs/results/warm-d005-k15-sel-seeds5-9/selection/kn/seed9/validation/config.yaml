run_dir: sel/kn-seed9/validation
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
- kn-seed9/checkpoints/iter_000010.pt
- kn-seed9/checkpoints/iter_000020.pt
- kn-seed9/checkpoints/iter_000030.pt
- kn-seed9/checkpoints/iter_000040.pt
- kn-seed9/checkpoints/iter_000050.pt
- kn-seed9/checkpoints/iter_000060.pt
- kn-seed9/checkpoints/iter_000070.pt
- kn-seed9/checkpoints/iter_000080.pt
- kn-seed9/checkpoints/final.pt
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
- it83
episodes: 16
corruption_probs:
- 0.0
- 0.95
attacks:
- first_order@teacher
- first_order@policy_critic
attack: first_order
attack_target: teacher
teacher: nominal_tuned_seed9
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 79000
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
