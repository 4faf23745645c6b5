run_dir: wx2p-seed14/seed14/eval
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
- wx2p-seed14/seed14/nominal/checkpoints/final.pt
- wx2p-seed14/seed14/robust/checkpoints/iter_000140.pt
- wx2p-seed14/seed14/neither/checkpoints/iter_000130.pt
policy: ''
labels:
- nominal
- warm_d005_x2_sel
- neither_warm_d005_x2_sel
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
teacher: wx2p-seed14/seed14/nominal/checkpoints/final.pt
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 34000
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
