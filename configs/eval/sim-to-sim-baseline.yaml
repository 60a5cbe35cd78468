# Sim-to-sim: the baseline controller, tuned on the 2D core, on the 2D core and on the MuJoCo
# core (docs/mujoco.md), on the same seeds (the paired design holds across physics: one seed,
# one world and one stream of freight arrivals on either core).
#
#   hhamr eval --preset sim-to-sim-baseline --scenario factory-4 \
#       --out docs/results/sim-to-sim-baseline/factory-4
#
# The controller configuration is named, not left to the default: the coordination file is
# given as a controller argument, so the report reproduces whatever the baseline's default
# becomes.
description: >-
  The baseline controller (tuned on the 2D core; coordination baseline/coordination.yaml) on
  the 2D numba core and on the MuJoCo rigid-body core, same seeds and worlds: what changes when
  wheels slip, robots have mass and contacts are compliant.
scenario: factory-4
seeds: 10
minutes: 10
seed: 0
controllers:
  - label: baseline@2d
    controller: baseline
    physics: 2d
    kwargs: {coordination: baseline/coordination.yaml}
  - label: baseline@mujoco
    controller: baseline
    physics: mujoco
    kwargs: {coordination: baseline/coordination.yaml}
