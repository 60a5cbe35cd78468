# The emergent-vs-learned study on factory-4 (the paper's reference scenario), grouped into
# methods for the method-level statistics (summary.json, train.stats): every learned piece's
# training seeds form one method, each control (the hand-crafted decisions through a learned
# interface, policies.learned.controls) is its own method, and every method is compared with
# the hand-crafted controller on the headline metric, throughput per hour (train.metrics:
# first deliveries + dispatches; relocations excluded).
#
#   hhamr eval --preset learned-study --out docs/results/learned-study/factory-4
#
#   hhamr eval --preset learned-study --set freight.arrival.phases.heavy.rate=0.08 \
#       --set freight.arrival.phases.normal.rate=0.04 --out out/learned-study-busy
#
# The shipped runs have 2 training seeds per piece (1 for tactic-long, both and end-to-end); a
# new seed is added as one more controller with the method's label.
#
# The controller config. The runs were trained inside the controller of
# configs/controllers/baseline-queue.yaml (the coordination of earlier versions; it reproduces
# the first study's hand-crafted reference, docs/results/learned-factory-4, bit for bit on its
# 20 episodes). Their folders carry that config as the version that wrote them did: only the
# fields it set, with the dispatch mission under its earlier name (relocating_objects), which
# today names the box-to-box relocation of section 5.3; read today, it builds a controller that
# never dispatches. So every controller here is given baseline-queue.yaml (RUN:config=FILE):
# the reference is the hand-crafted controller the runs were trained inside, and a difference
# is the learned piece's. Today's default baseline (configs/controllers/baseline.yaml, the
# paper's coordination) is reported beside it as a method of its own.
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
  - label: hand-crafted
    controller: baseline
    kwargs: {config: configs/controllers/baseline-queue.yaml}
    method: hand-crafted
  - {label: baseline, controller: baseline, method: baseline-today}
  - {label: motivation-s0, controller: docs/results/runs/motivation-factory-4-s0, kwargs: {config: configs/controllers/baseline-queue.yaml}, method: motivation}
  - {label: motivation-s1, controller: docs/results/runs/motivation-factory-4-s1, kwargs: {config: configs/controllers/baseline-queue.yaml}, method: motivation}
  - {label: tactic-s0, controller: docs/results/runs/tactic-factory-4-s0, kwargs: {config: configs/controllers/baseline-queue.yaml}, method: tactic}
  - {label: tactic-s1, controller: docs/results/runs/tactic-factory-4-s1, kwargs: {config: configs/controllers/baseline-queue.yaml}, method: tactic}
  - {label: tactic-long-s0, controller: docs/results/runs/tactic-factory-4-long-s0, kwargs: {config: configs/controllers/baseline-queue.yaml}, method: tactic-long}
  - label: both-s0
    controller: docs/results/runs/motivation-factory-4-s0+docs/results/runs/tactic-factory-4-s0
    kwargs: {config: configs/controllers/baseline-queue.yaml}
    method: both
  - {label: end-to-end-s0, controller: docs/results/runs/end-to-end-factory-4-s0, kwargs: {config: configs/controllers/baseline-queue.yaml}, method: end-to-end}
  # controls: the hand-crafted decisions through the tactic interface (every 5 s, as the
  # tactic runs decide) and through the residual motivation interface (gain 1)
  - label: control-tactic
    controller: handcrafted-via-tactic
    kwargs: {run: docs/results/runs/tactic-factory-4-s0, config: configs/controllers/baseline-queue.yaml}
    method: control-tactic
  - label: control-motivation
    controller: handcrafted-via-motivation
    kwargs: {run: docs/results/runs/motivation-factory-4-s0, config: configs/controllers/baseline-queue.yaml}
    method: control-motivation
