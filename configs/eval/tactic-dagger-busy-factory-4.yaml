# The event-driven DAgger coordinator on busy-factory-4 (configs/train/tactic-dagger-busy-factory-4.yaml, one
# controller per training seed, method tactic-dagger) against the hand-crafted controller with
# the runs' controller config (the default baseline's files, copied into the run folders) and
# the event-driven control: the hand-crafted decisions through the same interface (decisions on
# the coordinator's events, applied from the next control step; policies.learned.controls).
# Five training seeds (0-4), one controller each.
#
#   hhamr eval --preset tactic-dagger-busy-factory-4 --out docs/results/learned-study/tactic-dagger-busy-factory-4-5-seeds
#
# The shipped report was made as two calls on the same episodes (the same scenario, seeds,
# minutes and batch seed; each controller runs the same episodes whatever else is in the call):
# docs/results/learned-study/tactic-dagger-busy-factory-4 (hand-crafted, the control, dagger-s0)
# and docs/results/learned-study/tactic-dagger-busy-factory-4-5-seeds/seeds-1-4 (dagger-s1 ..
# dagger-s4), joined by python -m train.stats join (results.csv and summary.json beside it).
description: >-
  Event-driven DAgger coordinator against the hand-crafted controller and the event-driven
  control on busy-factory-4 (five training seeds); method-level statistics over training seeds and episodes in summary.json.
scenario: busy-factory-4
seeds: 20
minutes: 10
seed: 1000
headline: throughput_per_hour
reference_method: hand-crafted
controllers:
  - label: hand-crafted
    controller: baseline
    kwargs: {config: docs/results/runs/tactic-dagger-busy-factory-4-s0/controller/baseline.yaml}
    method: hand-crafted
  - label: control-tactic-events
    controller: handcrafted-via-tactic
    kwargs: {run: docs/results/runs/tactic-dagger-busy-factory-4-s0}
    method: control-tactic-events
  - {label: dagger-s0, controller: docs/results/runs/tactic-dagger-busy-factory-4-s0, method: tactic-dagger}
  - {label: dagger-s1, controller: docs/results/runs/tactic-dagger-busy-factory-4-s1, method: tactic-dagger}
  - {label: dagger-s2, controller: docs/results/runs/tactic-dagger-busy-factory-4-s2, method: tactic-dagger}
  - {label: dagger-s3, controller: docs/results/runs/tactic-dagger-busy-factory-4-s3, method: tactic-dagger}
  - {label: dagger-s4, controller: docs/results/runs/tactic-dagger-busy-factory-4-s4, method: tactic-dagger}
