# Two short trials, for the tests and a first try (a few minutes on 2 cores, most of it
# each trial's worker importing torch and compiling the kernels):
#
#   hhamr sweep --config configs/sweep/tiny.yaml --out runs/sweep-tiny
#
# Each trial trains residual learned motivations on the tiny scenario for 64 steps (the
# tiny-motivation train config) with its own training seed, then evaluates the trained policy
# against the hand-crafted baseline on the same 2 seeds. The aggregated report is in
# runs/sweep-tiny/report/report.md, the trials and their cost in runs/sweep-tiny/trials.md.
description: >-
  Two training seeds of the tiny learned-motivation run, each evaluated against the baseline
  on the same seeds: the smallest sweep that exercises training, evaluation and aggregation.
train:
  kind: motivation
  config: tiny-motivation
  timesteps: 64
eval:
  scenario: tiny
  controllers: [baseline]
  seeds: 2
  minutes: 0.5
grid:
  train.seed: [0, 1]
metric: eval/deliveries_per_hour
mode: max
