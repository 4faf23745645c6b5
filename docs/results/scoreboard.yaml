# Every phase-2 procedure of docs/report-tuned.md under the issue's protocol (strongest-attack suite, greedy and
# sampled), one row each: python tools/scoreboard.py docs/results/scoreboard.yaml
# Each entry is the tools/headline.py pool of its report section: `seeds` the folders whose training seeds are
# pooled (the teachers' sweeps first: tuned-strongest-100 for seeds 0-4, tuned-seeds5-9 for seeds 5-9), `add` the
# sweeps of the same traffic that join them, `control` the matched procedure without the KL terms, `episodes` the
# first N episodes of every cell where sweeps of 100 and 50 episodes are pooled. `_sel`: the checkpoint chosen on
# validation traffic (tools/select_checkpoint.py, or reproduce's selection stage); otherwise the final checkpoint.
stages:
  - {policy: robust, control: neither, seeds: [paper-strongest-5], note: "paper preset (16 episodes per R)"}
  - {policy: robust, control: neither, seeds: [tuned-strongest-100], note: "tuned preset, robust_tuned"}
  - {policy: neither, seeds: [tuned-strongest-100], note: "tuned preset, neither_tuned"}
  - {policy: robust, control: neither, seeds: [tuned-strongest-100, tuned-seeds5-9], episodes: 50,
     note: "tuned preset, ten seeds"}
  - {policy: robust_x4, seeds: [tuned-strongest-100], add: [robust-x4-strongest-100], note: "4x budget"}
  - {policy: x4_d005, control: neither_x4_d005, seeds: [tuned-strongest-100],
     add: [robust-x4-d005-strongest-100, delay-screen-seed2/d005, neither-x4-d005-strongest-100],
     note: "4x budget, delay term"}
  - {policy: neither_x4_d005, seeds: [tuned-strongest-100], add: [neither-x4-d005-strongest-100],
     note: "4x budget, delay term, no KL terms"}
  - {policy: warm_d005, control: neither_warm_d005, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-strongest-100, neither-warm-d005-strongest-100], note: "warm start, delay term"}
  - {policy: neither_warm_d005, seeds: [tuned-strongest-100], add: [neither-warm-d005-strongest-100],
     note: "warm start, delay term, no KL terms"}
  - {policy: warm_d005, control: neither_warm_d005, seeds: [tuned-strongest-100, tuned-seeds5-9], episodes: 50,
     add: [robust-warm-d005-strongest-100, neither-warm-d005-strongest-100, warm-d005-sel-seeds5-9/last],
     note: "warm start, delay term, ten seeds (5-9: the selection runs' final checkpoints)"}
  - {policy: neither_warm_d005, seeds: [tuned-strongest-100, tuned-seeds5-9], episodes: 50,
     add: [neither-warm-d005-strongest-100, warm-d005-sel-seeds5-9/last],
     note: "warm start, delay term, no KL terms, ten seeds"}
  - {policy: warm_d005, control: neither_warm_d005, seeds: [tuned-seeds5-9], add: [warm-d005-sel-seeds5-9/last],
     note: "warm start, delay term, seeds 5-9 only"}
  - {policy: warm_d005_hr, seeds: [tuned-seeds5-9], add: [warm-d005-hr-seeds5-9],
     note: "warm start, delay term, curriculum to R = 0.95, seeds 5-9"}
  - {policy: warm_d005_lin, seeds: [tuned-strongest-100], add: [robust-warm-d005-lin-strongest-100],
     note: "warm start, c_H annealed to 0"}
  - {policy: warm_d005_inv01, control: neither_warm_d005, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-inv01-strongest-100, neither-warm-d005-strongest-100], note: "warm start, lambda_inv = 0.1"}
  - {policy: warm_d005_last, seeds: [tuned-strongest-100], add: [robust-warm-d005-last-strongest-100],
     note: "warm start, retrained (the selection runs' final checkpoints)"}
  - {policy: warm_d005_sel, control: neither_warm_d005_sel, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-sel-strongest-100, neither-warm-d005-sel-strongest-100], note: "warm start, selected"}
  - {policy: neither_warm_d005_sel, seeds: [tuned-strongest-100], add: [neither-warm-d005-sel-strongest-100],
     note: "warm start, selected, no KL terms"}
  - {policy: warm_d005_x2_sel, control: neither_warm_d005_x2_sel, seeds: [tuned-strongest-100],
     add: [warm-d005-x2-sel-seeds0-4, neither-warm-d005-x2-sel-seeds0-4], note: "warm start, 2x budget, selected"}
  - {policy: neither_warm_d005_x2_sel, seeds: [tuned-strongest-100], add: [neither-warm-d005-x2-sel-seeds0-4],
     note: "warm start, 2x budget, selected, no KL terms"}
  - {policy: warm_d005_x2_sel, control: neither_warm_d005_x2_sel, seeds: [tuned-strongest-100, tuned-seeds5-9],
     episodes: 50, add: [warm-d005-x2-sel-seeds0-4, neither-warm-d005-x2-sel-seeds0-4, warm-d005-x2-sel-seeds5-9],
     note: "warm start, 2x budget, selected, ten seeds"}
  - {policy: neither_warm_d005_x2_sel, seeds: [tuned-strongest-100, tuned-seeds5-9], episodes: 50,
     add: [neither-warm-d005-x2-sel-seeds0-4, warm-d005-x2-sel-seeds5-9],
     note: "warm start, 2x budget, selected, no KL terms, ten seeds"}
  - {policy: warm_d005_x2_sel, control: neither_warm_d005_x2_sel, seeds: [tuned-warm-d005-sel-seeds10-13],
     add: [warm-d005-x2-sel-seeds10-13], note: "warm start, 2x budget, selected, held-out seeds 10-13"}
  - {policy: neither_warm_d005_x2_sel, seeds: [tuned-warm-d005-sel-seeds10-13], add: [warm-d005-x2-sel-seeds10-13],
     note: "warm start, 2x budget, selected, no KL terms, held-out seeds 10-13"}
  - {policy: warm_d005_x2_sel, control: neither_warm_d005_x2_sel, episodes: 50,
     seeds: [tuned-strongest-100, tuned-seeds5-9, tuned-warm-d005-sel-seeds10-13],
     add: [warm-d005-x2-sel-seeds0-4, neither-warm-d005-x2-sel-seeds0-4, warm-d005-x2-sel-seeds5-9,
           warm-d005-x2-sel-seeds10-13],
     note: "warm start, 2x budget, selected, fourteen seeds"}
  - {policy: neither_warm_d005_x2_sel, episodes: 50, seeds: [tuned-strongest-100, tuned-seeds5-9, tuned-warm-d005-sel-seeds10-13],
     add: [neither-warm-d005-x2-sel-seeds0-4, warm-d005-x2-sel-seeds5-9, warm-d005-x2-sel-seeds10-13],
     note: "warm start, 2x budget, selected, no KL terms, fourteen seeds"}
  - {policy: warm_d005_x2_sel, control: neither_warm_d005_x2_sel, seeds: [extended-suite-seeds0-4],
     note: "warm start, 2x budget, selected, under the suite and four gradient-free attacks (eight entries)"}
  - {policy: neither_warm_d005_x2_sel, seeds: [extended-suite-seeds0-4],
     note: "warm start, 2x budget, selected, no KL terms, under eight entries"}
  - {policy: warm_d005_x2_sel9, control: neither_warm_d005_x2_sel9, episodes: 50,
     seeds: [tuned-strongest-100, tuned-seeds5-9, tuned-warm-d005-sel-seeds10-13], add: [warm-d005-x2-nine-candidates],
     note: "warm start, 2x budget, selected among 9 checkpoints, fourteen seeds"}
  - {policy: neither_warm_d005_x2_sel9, episodes: 50,
     seeds: [tuned-strongest-100, tuned-seeds5-9, tuned-warm-d005-sel-seeds10-13], add: [warm-d005-x2-nine-candidates],
     note: "warm start, 2x budget, selected among 9 checkpoints, no KL terms, fourteen seeds"}
  - {policy: warm_d005_sel, control: neither_warm_d005_sel, seeds: [tuned-strongest-100, tuned-seeds5-9], episodes: 50,
     add: [robust-warm-d005-sel-strongest-100, neither-warm-d005-sel-strongest-100, warm-d005-sel-seeds5-9],
     note: "warm start, selected, ten seeds"}
  - {policy: neither_warm_d005_sel, seeds: [tuned-strongest-100, tuned-seeds5-9], episodes: 50,
     add: [neither-warm-d005-sel-strongest-100, warm-d005-sel-seeds5-9],
     note: "warm start, selected, no KL terms, ten seeds"}
  - {policy: warm_d005_sel, control: neither_warm_d005_sel, seeds: [tuned-warm-d005-sel-seeds10-13],
     note: "warm start, selected, held-out seeds 10-13 (reproduce preset=tuned_warm_d005_sel)"}
  - {policy: neither_warm_d005_sel, seeds: [tuned-warm-d005-sel-seeds10-13],
     note: "warm start, selected, no KL terms, held-out seeds 10-13"}
  - {policy: warm_d005_sel, control: neither_warm_d005_sel, episodes: 50,
     seeds: [tuned-strongest-100, tuned-seeds5-9, tuned-warm-d005-sel-seeds10-13],
     add: [robust-warm-d005-sel-strongest-100, neither-warm-d005-sel-strongest-100, warm-d005-sel-seeds5-9],
     note: "warm start, selected, fourteen seeds"}
  - {policy: neither_warm_d005_sel, episodes: 50, seeds: [tuned-strongest-100, tuned-seeds5-9, tuned-warm-d005-sel-seeds10-13],
     add: [neither-warm-d005-sel-strongest-100, warm-d005-sel-seeds5-9],
     note: "warm start, selected, no KL terms, fourteen seeds"}
  - {policy: warm_d005_k15, control: neither_warm_d005_k15, seeds: [tuned-strongest-100],
     add: [warm-d005-k15-sel-strongest-100/last, neither-warm-d005-k15-sel-strongest-100/last],
     note: "warm start, 1.5x training box (kappa_scale=1.5)"}
  - {policy: neither_warm_d005_k15, seeds: [tuned-strongest-100], add: [neither-warm-d005-k15-sel-strongest-100/last],
     note: "warm start, 1.5x training box, no KL terms"}
  - {policy: warm_d005_k15_sel, control: neither_warm_d005_k15_sel, seeds: [tuned-strongest-100],
     add: [warm-d005-k15-sel-strongest-100, neither-warm-d005-k15-sel-strongest-100],
     note: "warm start, 1.5x training box, selected"}
  - {policy: neither_warm_d005_k15_sel, seeds: [tuned-strongest-100], add: [neither-warm-d005-k15-sel-strongest-100],
     note: "warm start, 1.5x training box, selected, no KL terms"}
  - {policy: warm_d005_k15, control: neither_warm_d005_k15, seeds: [tuned-strongest-100, tuned-seeds5-9], episodes: 50,
     add: [warm-d005-k15-sel-strongest-100/last, neither-warm-d005-k15-sel-strongest-100/last,
           warm-d005-k15-sel-seeds5-9/last],
     note: "warm start, 1.5x training box, ten seeds"}
  - {policy: neither_warm_d005_k15, seeds: [tuned-strongest-100, tuned-seeds5-9], episodes: 50,
     add: [neither-warm-d005-k15-sel-strongest-100/last, warm-d005-k15-sel-seeds5-9/last],
     note: "warm start, 1.5x training box, no KL terms, ten seeds"}
  - {policy: warm_d005_k15_sel, control: neither_warm_d005_k15_sel, seeds: [tuned-strongest-100, tuned-seeds5-9],
     episodes: 50, add: [warm-d005-k15-sel-strongest-100, neither-warm-d005-k15-sel-strongest-100,
                         warm-d005-k15-sel-seeds5-9],
     note: "warm start, 1.5x training box, selected, ten seeds"}
  - {policy: neither_warm_d005_k15_sel, seeds: [tuned-strongest-100, tuned-seeds5-9], episodes: 50,
     add: [neither-warm-d005-k15-sel-strongest-100, warm-d005-k15-sel-seeds5-9],
     note: "warm start, 1.5x training box, selected, no KL terms, ten seeds"}
  - {policy: warm_d005_lra, control: neither_warm_d005_lra, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-lra-strongest-100, neither-warm-d005-lra-strongest-100], note: "warm start, lr annealed to 0"}
  - {policy: warm_d005_pc, control: neither_warm_d005_pc, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-pc-strongest-100, neither-warm-d005-pc-strongest-100],
     note: "warm start, trained against its own critic"}
  - {policy: warm_d005_pc_sel, control: neither_warm_d005_pc_sel, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-pc-sel-strongest-100, neither-warm-d005-pc-sel-strongest-100],
     note: "warm start, own critic, selected"}
  - {policy: warm_d005_mad, control: neither_warm_d005_mad, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-mad-strongest-100, neither-warm-d005-mad-strongest-100],
     note: "warm start, trained against its own MAD attack"}
  - {policy: warm_d005_mix, control: neither_warm_d005_mix, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-mix-strongest-100, neither-warm-d005-mix-strongest-100],
     note: "warm start, mixed adversary"}
  - {policy: warm_d005_mix_compact, control: neither_warm_d005_mix_compact, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-mix-compact-strongest-100, neither-warm-d005-mix-compact-strongest-100],
     note: "warm start, mixed adversary, retrained"}
  - {policy: warm_d005_mix_compact_sel, control: neither_warm_d005_mix_compact_sel, seeds: [tuned-strongest-100],
     add: [robust-warm-d005-mix-compact-sel-strongest-100, neither-warm-d005-mix-compact-sel-strongest-100],
     note: "warm start, mixed adversary, selected"}
