# The controls of the learned study alone (a short, cheap check of what the learned interfaces
# change): the hand-crafted controller with the shipped runs' controller config, the same
# hand-crafted decisions through the tactic interface (every 5 s, as the tactic runs decide) and
# through the residual motivation interface, and the tactic runs those controls stand beside.
#
#   hhamr eval --preset learned-controls --out docs/results/learned-controls-factory-4
description: >-
  What the learned interfaces change by themselves: the hand-crafted decisions through the
  learned coordinator's interface and through the residual motivation interface, against the
  hand-crafted controller with the same controller config, and the learned coordinators.
scenario: factory-4
seeds: 20
minutes: 10
seed: 1000
headline: throughput_per_hour
reference_method: hand-crafted
controllers:
  - label: baseline-run-config
    controller: baseline
    kwargs: {config: docs/results/runs/motivation-factory-4-s0/controller/baseline.yaml}
    method: hand-crafted
  - label: control-tactic
    controller: handcrafted-via-tactic
    kwargs: {run: docs/results/runs/tactic-factory-4-s0}
    method: control-tactic
  - label: control-motivation
    controller: handcrafted-via-motivation
    kwargs: {run: docs/results/runs/motivation-factory-4-s0}
    method: control-motivation
  - {label: tactic-s0, controller: docs/results/runs/tactic-factory-4-s0, method: tactic}
  - {label: tactic-s1, controller: docs/results/runs/tactic-factory-4-s1, method: tactic}
