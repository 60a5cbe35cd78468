# Sim-to-sim: the baseline controller for rigid-body physics (configs/controllers/
# baseline-contact.yaml: the default with the bumper back-off and contact_inflation) on the 2D
# core and on the MuJoCo core (docs/mujoco.md), on the same seeds as sim-to-sim-baseline.
#
#   hhamr eval --preset sim-to-sim-contact --scenario factory-4 \
#       --out docs/results/sim-to-sim-baseline/factory-4-contact
#
# The controller is named field by field, not by its file: the behaviours file, the coordination
# file and the contact inflation are controller arguments on top of the baseline's defaults, so
# the report reproduces the same controller whatever the baseline's default becomes.
description: >-
  The default baseline controller (the paper's coordination baseline/coordination-paper.yaml)
  with the bumper back-off (behaviours baseline/behaviours-contact.yaml) and contact_inflation
  (the localiser's position std grows 0.4 m and its heading std 0.5 rad per second of bumper
  contact) on the 2D numba core and on the MuJoCo rigid-body core, same seeds and worlds.
scenario: factory-4
seeds: 10
minutes: 10
seed: 0
controllers:
  - label: baseline-contact@2d
    controller: baseline
    physics: 2d
    kwargs:
      behaviours: baseline/behaviours-contact.yaml
      coordination: baseline/coordination-paper.yaml
      contact_inflation: {position_rate: 0.4, heading_rate: 0.5}
  - label: baseline-contact@mujoco
    controller: baseline
    physics: mujoco
    kwargs:
      behaviours: baseline/behaviours-contact.yaml
      coordination: baseline/coordination-paper.yaml
      contact_inflation: {position_rate: 0.4, heading_rate: 0.5}
