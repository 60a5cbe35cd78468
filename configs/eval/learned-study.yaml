# The emergent-vs-learned study on factory-4 (the paper's reference scenario), grouped into
# methods for the method-level statistics (summary.json, train.stats): every learned piece's
# training seeds form one method, each control (the hand-crafted decisions through a learned
# interface, policies.learned.controls) is its own method, and every method is compared with
# the hand-crafted controller on the headline metric, throughput per hour (train.metrics:
# first deliveries + dispatches; relocations excluded).
#
#   hhamr eval --preset learned-study --out docs/results/learned-study/factory-4
#
# (docs/results/learned-study/factory-4 is this call. Its reference is built from the config the
# first study's run folders carry, which today gives another controller than the first study's
# reference, baseline-queue: 72.6 deliveries per hour against 83.0 on the same worlds; its
# README says why it is not in the study's family.)
#   hhamr eval --preset learned-study --set freight.arrival.phases.heavy.rate=0.08 \
#       --set freight.arrival.phases.normal.rate=0.04 --out out/learned-study-busy
#
# The shipped runs have 2 training seeds per piece (1 for tactic-long, both and end-to-end); a
# new seed is added as one more controller with the method's label.
#
# The reference is the hand-crafted controller with the controller config the runs were
# trained inside (every shipped run's controller/ copy is the same), so that a difference is
# the learned piece's, not a change of the baseline config made after training; today's
# default baseline (configs/controllers/baseline.yaml) is reported beside it as a method of its
# own.
description: >-
  Emergent (the paper's hand-crafted motivations and coordinator) against learned motivations,
  learned mission assignment, both, and the controls that take the hand-crafted decisions
  through each learned interface; method-level statistics over training seeds and episodes
  in summary.json.
scenario: factory-4
seeds: 20
minutes: 30
seed: 1000
headline: throughput_per_hour
reference_method: hand-crafted
controllers:
  - label: baseline-run-config
    controller: baseline
    kwargs: {config: docs/results/runs/motivation-factory-4-s0/controller/baseline.yaml}
    method: hand-crafted
  - {label: baseline, controller: baseline, method: baseline-today}
  - {label: motivation-s0, controller: docs/results/runs/motivation-factory-4-s0, method: motivation}
  - {label: motivation-s1, controller: docs/results/runs/motivation-factory-4-s1, method: motivation}
  - {label: tactic-s0, controller: docs/results/runs/tactic-factory-4-s0, method: tactic}
  - {label: tactic-s1, controller: docs/results/runs/tactic-factory-4-s1, method: tactic}
  - {label: tactic-long-s0, controller: docs/results/runs/tactic-factory-4-long-s0, method: tactic-long}
  - label: both-s0
    controller: docs/results/runs/motivation-factory-4-s0+docs/results/runs/tactic-factory-4-s0
    method: both
  - {label: end-to-end-s0, controller: docs/results/runs/end-to-end-factory-4-s0, method: end-to-end}
  # controls: the hand-crafted decisions through the tactic interface (every 5 s, as the
  # tactic runs decide) and through the residual motivation interface (gain 1)
  - label: control-tactic
    controller: handcrafted-via-tactic
    kwargs: {run: docs/results/runs/tactic-factory-4-s0}
    method: control-tactic
  - label: control-motivation
    controller: handcrafted-via-motivation
    kwargs: {run: docs/results/runs/motivation-factory-4-s0}
    method: control-motivation
