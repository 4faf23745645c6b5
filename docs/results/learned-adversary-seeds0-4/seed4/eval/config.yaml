run_dir: docs/results/learned-adversary-seeds0-4/seed4/eval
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
- nominal_tuned_seed4
- robust_warm_d005_x2_sel_tuned_seed4
- neither_warm_d005_x2_sel_tuned_seed4
policy: ''
labels:
- nominal
- warm_d005_x2_sel
- neither_warm_d005_x2_sel
episodes: 100
corruption_probs:
- 0
- 0.15
- 0.35
- 0.5
- 0.95
attacks:
- first_order@teacher
- first_order@policy_critic
- pgd@policy_critic
- policy_kl@policy_actor
- random_sign
- uniform
- drag_off
- shared_source
- pa_ad@adversary
attack: first_order
attack_target: teacher
teacher: nominal_tuned_seed4
adversaries:
- docs/results/learned-adversary-seeds0-4/directors/nominal-seed4.pt
- docs/results/learned-adversary-seeds0-4/directors/warm_d005_x2_sel-seed4.pt
- docs/results/learned-adversary-seeds0-4/directors/neither_warm_d005_x2_sel-seed4.pt
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 24000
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
