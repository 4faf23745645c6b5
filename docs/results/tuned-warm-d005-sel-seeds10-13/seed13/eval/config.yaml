run_dir: /work/runs/wds-seed13/seed13/eval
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
- /work/runs/wds-seed13/seed13/nominal/checkpoints/final.pt
- /work/runs/wds-seed13/seed13/robust/checkpoints/iter_000070.pt
- /work/runs/wds-seed13/seed13/neither/checkpoints/iter_000070.pt
policy: ''
labels:
- nominal
- warm_d005_sel
- neither_warm_d005_sel
episodes: 50
corruption_probs:
- 0.0
- 0.15
- 0.35
- 0.5
- 0.95
attacks:
- first_order@teacher
- first_order@policy_critic
- pgd@policy_critic
- policy_kl@policy_actor
attack: first_order
attack_target: teacher
teacher: /work/runs/wds-seed13/seed13/nominal/checkpoints/final.pt
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 33000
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
