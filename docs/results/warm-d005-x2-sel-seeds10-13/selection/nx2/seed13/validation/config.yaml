run_dir: sel/nx2-seed13/validation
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
- nx2-seed13/checkpoints/iter_000010.pt
- nx2-seed13/checkpoints/iter_000020.pt
- nx2-seed13/checkpoints/iter_000030.pt
- nx2-seed13/checkpoints/iter_000040.pt
- nx2-seed13/checkpoints/iter_000050.pt
- nx2-seed13/checkpoints/iter_000060.pt
- nx2-seed13/checkpoints/iter_000070.pt
- nx2-seed13/checkpoints/iter_000080.pt
- nx2-seed13/checkpoints/iter_000090.pt
- nx2-seed13/checkpoints/iter_000100.pt
- nx2-seed13/checkpoints/iter_000110.pt
- nx2-seed13/checkpoints/iter_000120.pt
- nx2-seed13/checkpoints/iter_000130.pt
- nx2-seed13/checkpoints/iter_000140.pt
- nx2-seed13/checkpoints/iter_000150.pt
- nx2-seed13/checkpoints/iter_000160.pt
- nx2-seed13/checkpoints/iter_000170.pt
- nx2-seed13/checkpoints/final.pt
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
- it90
- it100
- it110
- it120
- it130
- it140
- it150
- it160
- it170
- it174
episodes: 16
corruption_probs:
- 0.0
- 0.95
attacks:
- first_order@teacher
- first_order@policy_critic
attack: first_order
attack_target: teacher
teacher: nominal_tuned_seed13
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 83000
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
