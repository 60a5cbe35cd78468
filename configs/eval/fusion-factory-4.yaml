# Learned fusion on factory-4 (configs/train/fusion-factory-4.yaml at 1 M of the preset's 8 M
# robot-steps, five training seeds, method fusion) against the hand-crafted controller with the
# runs' controller config and the fusion control (eq. (3)'s weights through the learned
# interface, policies.learned.fusion_controllers), 20 episodes x 10 simulated minutes.
#
#   hhamr eval --preset fusion-factory-4 --out docs/results/learned-study/fusion-factory-4-5-seeds
#
# The shipped report was made as two calls on the same episodes (the same scenario, seeds,
# minutes and batch seed; each controller runs the same episodes whatever else is in the call):
# docs/results/fusion-factory-4 (baseline, control, fusion: seed 0) and
# docs/results/learned-study/fusion-factory-4-5-seeds/seeds-1-4 (fusion-s1 .. fusion-s4), joined
# by python -m train.stats join (results.csv and summary.json beside it).
description: >-
  Learned fusion (five training seeds at 1 M robot-steps) against the hand-crafted controller
  and the fusion control on factory-4; method-level statistics in summary.json.
scenario: factory-4
seeds: 20
minutes: 10
seed: 1000
headline: throughput_per_hour
reference_method: hand-crafted
controllers:
  - label: baseline
    controller: baseline
    kwargs: {config: docs/results/runs/fusion-factory-4-s0-1m/controller/baseline.yaml}
    method: hand-crafted
  - label: control
    controller: handcrafted-via-fusion
    kwargs: {run: docs/results/runs/fusion-factory-4-s0-1m}
    method: control-fusion
  - {label: fusion, controller: docs/results/runs/fusion-factory-4-s0-1m, method: fusion}
  - {label: fusion-s1, controller: docs/results/runs/fusion-factory-4-s1-1m, method: fusion}
  - {label: fusion-s2, controller: docs/results/runs/fusion-factory-4-s2-1m, method: fusion}
  - {label: fusion-s3, controller: docs/results/runs/fusion-factory-4-s3-1m, method: fusion}
  - {label: fusion-s4, controller: docs/results/runs/fusion-factory-4-s4-1m, method: fusion}
