run_dir: /work/runs/pa/learned/seed3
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
- nominal_tuned_seed3
- robust_warm_d005_x2_sel_tuned_seed3
- neither_warm_d005_x2_sel_tuned_seed3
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
- pa_ad@adversary
attack: first_order
attack_target: teacher
teacher: nominal_tuned_seed3
adversaries:
- docs/results/learned-adversary-seeds0-4/directors/nominal-seed3.pt
- docs/results/learned-adversary-seeds0-4/directors/warm_d005_x2_sel-seed3.pt
- docs/results/learned-adversary-seeds0-4/directors/neither_warm_d005_x2_sel-seed3.pt
action_modes:
- greedy
- sampled
greedy: true
max_batch: 1050
eval_seed: 23000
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
