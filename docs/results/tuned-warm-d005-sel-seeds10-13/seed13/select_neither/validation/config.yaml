run_dir: /work/runs/wds-seed13/seed13/select_neither/validation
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
- /work/runs/wds-seed13/seed13/neither/checkpoints/iter_000010.pt
- /work/runs/wds-seed13/seed13/neither/checkpoints/iter_000020.pt
- /work/runs/wds-seed13/seed13/neither/checkpoints/iter_000030.pt
- /work/runs/wds-seed13/seed13/neither/checkpoints/iter_000040.pt
- /work/runs/wds-seed13/seed13/neither/checkpoints/iter_000050.pt
- /work/runs/wds-seed13/seed13/neither/checkpoints/iter_000060.pt
- /work/runs/wds-seed13/seed13/neither/checkpoints/iter_000070.pt
- /work/runs/wds-seed13/seed13/neither/checkpoints/iter_000080.pt
- /work/runs/wds-seed13/seed13/neither/checkpoints/final.pt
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
- it86
episodes: 16
corruption_probs:
- 0.0
- 0.95
attacks:
- first_order@teacher
- first_order@policy_critic
attack: first_order
attack_target: teacher
teacher: /work/runs/wds-seed13/seed13/nominal/checkpoints/final.pt
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 83000
bootstrap_reps: 2000
plot: true
workers: 2
simulator: airspace
backend: local
ray:
  address: ''
  num_cpus_per_task: 1.0
  max_retries: 3
resume: ''
