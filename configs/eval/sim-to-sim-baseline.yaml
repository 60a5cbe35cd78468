# Sim-to-sim: the baseline controller, tuned on the 2D core, on the 2D core and on the MuJoCo
# core (docs/mujoco.md), on the same seeds (the paired design holds across physics: one seed,
# one world and one stream of freight arrivals on either core).
#
#   hhamr eval --preset sim-to-sim-baseline --scenario factory-4 \
#       --out docs/results/sim-to-sim-baseline/factory-4
#
# The controller configuration is named, not left to the default: the default controller's
# files (configs/controllers/baseline.yaml: baseline/behaviours.yaml and the paper's coordination
# baseline/coordination-paper.yaml) are given as controller arguments, so the report reproduces
# this controller whatever the baseline's default becomes.
description: >-
  The default baseline controller (tuned on the 2D core; behaviours baseline/behaviours.yaml,
  the paper's coordination baseline/coordination-paper.yaml) on the 2D numba core and on the
  MuJoCo rigid-body core, same seeds and worlds: what changes when wheels slip, robots have mass
  and contacts are compliant.
scenario: factory-4
seeds: 10
minutes: 10
seed: 0
controllers:
  - label: baseline@2d
    controller: baseline
    physics: 2d
    kwargs: {behaviours: baseline/behaviours.yaml, coordination: baseline/coordination-paper.yaml}
  - label: baseline@mujoco
    controller: baseline
    physics: mujoco
    kwargs: {behaviours: baseline/behaviours.yaml, coordination: baseline/coordination-paper.yaml}
