# The sweep behind the emergent-vs-learned study: 5 training seeds of each learned piece
# (residual learned motivations, learned tactic assignment) on factory-4, each trained policy
# evaluated against the hand-crafted baseline on the same 20 held-out 30-minute episodes.
#
#   hhamr sweep --config configs/sweep/learning-study.yaml --out runs/sweep-learning-study
#   hhamr sweep --config configs/sweep/learning-study.yaml --address auto      # on a cluster
#
# Cost, from the shipped runs of the same configs (docs/results/runs/*/run.yaml, wall_seconds
# while sharing 2 cores with other trainings): about 1,350 s per motivation training and
# 1,250-1,860 s per tactic training, plus the evaluation of each trial (the baseline and the
# trained policy, 20 episodes of 18,000 steps). 10 trials at 1 CPU each: about 4 h on 2 cores,
# about 25 min on a 10-CPU cluster.
description: >-
  Training seeds x learned pieces on factory-4 (5 x 2 trials), each trained policy compared
  with the hand-crafted baseline on the same 20 held-out 30-minute episodes (batch seed 1000,
  as the shipped learned-factory-4 report).
train:
  kind: motivation
  config: motivation-factory-4
eval:
  scenario: factory-4
  controllers: [baseline]
  seeds: 20
  minutes: 30
  seed: 1000
grid:
  train:
    - {label: motivation, kind: motivation, config: motivation-factory-4}
    - {label: tactic, kind: tactic, config: tactic-factory-4}
  train.seed: [0, 1, 2, 3, 4]
metric: eval/diff/deliveries_per_hour
mode: max
cpus_per_trial: 1
