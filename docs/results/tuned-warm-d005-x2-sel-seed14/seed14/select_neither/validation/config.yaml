run_dir: wx2p-seed14/seed14/select_neither/validation
overwrite: false
seed: 0
device: cpu
threads: 0
progress: false
env: {}
logger:
  backend: csv
  project: torchrl-suas
  wandb_mode: offline
policies:
- wx2p-seed14/seed14/neither/checkpoints/iter_000010.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000020.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000030.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000040.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000050.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000060.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000070.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000080.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000090.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000100.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000110.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000120.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000130.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000140.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000150.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000160.pt
- wx2p-seed14/seed14/neither/checkpoints/final.pt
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
- it166
episodes: 16
corruption_probs:
- 0.0
- 0.95
attacks:
- first_order@teacher
- first_order@policy_critic
attack: first_order
attack_target: teacher
teacher: wx2p-seed14/seed14/nominal/checkpoints/final.pt
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 84000
bootstrap_reps: 2000
plot: false
workers: 2
simulator: airspace
backend: local
ray:
  address: ''
  num_cpus_per_task: 1.0
  max_retries: 3
resume: ''
