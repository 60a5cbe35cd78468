# The event-driven DAgger coordinator on busy-factory-4 (configs/train/tactic-dagger-busy-factory-4.yaml, one
# controller per training seed, method tactic-dagger) against the hand-crafted controller with
# the runs' controller config (the default baseline's files, copied into the run folders) and
# the event-driven control: the hand-crafted decisions through the same interface (decisions on
# the coordinator's events, applied from the next control step; policies.learned.controls).
# One training seed (0): more were not affordable on the shared 2-core machine (one DAgger
# run took 19 minutes there); a new seed is one more controller of the method.
#
#   hhamr eval --preset tactic-dagger-busy-factory-4 --out docs/results/learned-study/tactic-dagger-busy-factory-4
description: >-
  Event-driven DAgger coordinator against the hand-crafted controller and the event-driven
  control on busy-factory-4; method-level statistics over training seeds and episodes in summary.json.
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
