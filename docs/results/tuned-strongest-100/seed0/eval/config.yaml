run_dir: <run>/tuned-strongest-100/seed0/eval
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
- torchrl_suas/pretrained/nominal_tuned.pt
- torchrl_suas/pretrained/robust_tuned.pt
- torchrl_suas/pretrained/neither_tuned.pt
policy: ''
labels:
- nominal
- robust
- neither
episodes: 100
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
teacher: torchrl_suas/pretrained/nominal_tuned.pt
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 20000
bootstrap_reps: 2000
plot: true
workers: 2
simulator: airspace
backend: local
ray:
  address: ''
  num_cpus_per_task: 1.0
  max_retries: 3
