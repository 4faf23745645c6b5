run_dir: /work/runs/valswa/seed3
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
- swa/wv-seed3.pt
- swa/nv-seed3.pt
- swa/pc-seed3.pt
- swa/npc-seed3.pt
policy: ''
labels:
- wv_swa
- nv_swa
- pc_swa
- npc_swa
episodes: 16
corruption_probs:
- 0.0
- 0.95
attacks:
- first_order@teacher
- first_order@policy_critic
attack: first_order
attack_target: teacher
teacher: nominal_tuned_seed3
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 73000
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
