# The learned-motivation study on busy-factory-4 (the factory with headroom: about 152 freight
# offered per hour against the baseline's 107 served), grouped into methods for the
# method-level statistics (summary.json, train.stats: IQM, bootstrap crossed over training
# seeds x episodes, paired t and Wilcoxon, Holm across the comparisons):
#   - hand-crafted: the paper's motivation functions (the reference), with the controller
#     config the runs were trained inside (the same as today's default baseline.yaml);
#   - motivation-busy: the training seeds of configs/train/motivation-busy-factory-4.yaml
#     (semi-MDP 1 s decisions, additive residual, rich observation, gSDE, throughput reward):
#     5 seeds (0, 1, 2, 3, 4); a new seed is one more controller with the
#     method's label;
#   - control-motivation-busy: the hand-crafted motivations through the same interface
#     (handcrafted-via-motivation with run s0's options: 1 s period, additive, rich).
# Headline: throughput per hour (train.metrics: first deliveries + dispatches), the quantity
# the runs' reward counts. Episodes: 10 simulated minutes, the length the runs trained on;
# every controller runs the same held-out seeds (batch seed 1000; the runs validated on seeds
# offset by 1,000,000 from their training seed).
#
#   hhamr eval --preset configs/eval/learned-study-busy.yaml \
#       --out docs/results/learned-study/busy-factory-4
#
# (docs/results/learned-study/busy-factory-4 is one call of this preset. The controllers had
# first been run in several calls with the same scenario, seeds, minutes and batch seed while
# later seeds trained; the joined rows equal this call's on every episode.)
description: >-
  Emergent (the paper's hand-crafted motivations) against learned motivations set up to win
  (5 training seeds) and the hand-crafted decisions through the learned interface, on
  busy-factory-4; method-level statistics in summary.json.
scenario: busy-factory-4
seeds: 16
minutes: 10
seed: 1000
headline: throughput_per_hour
reference_method: hand-crafted
controllers:
  - label: hand-crafted
    controller: baseline
    kwargs: {config: docs/results/runs/motivation-busy-factory-4-s0/controller/baseline.yaml}
    method: hand-crafted
  - {label: motivation-busy-s0, controller: docs/results/runs/motivation-busy-factory-4-s0, method: motivation-busy}
  - {label: motivation-busy-s1, controller: docs/results/runs/motivation-busy-factory-4-s1, method: motivation-busy}
  - {label: motivation-busy-s2, controller: docs/results/runs/motivation-busy-factory-4-s2, method: motivation-busy}
  - {label: motivation-busy-s3, controller: docs/results/runs/motivation-busy-factory-4-s3, method: motivation-busy}
  - {label: motivation-busy-s4, controller: docs/results/runs/motivation-busy-factory-4-s4, method: motivation-busy}
  - label: control-motivation-busy
    controller: handcrafted-via-motivation
    kwargs: {run: docs/results/runs/motivation-busy-factory-4-s0}
    method: control-motivation-busy
