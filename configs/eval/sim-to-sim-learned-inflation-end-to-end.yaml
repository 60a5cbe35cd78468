# Sim-to-sim: the shipped learned end-to-end run (trained on the 2D core) with the contact
# preset's localisation, contact_inflation, on the 2D core and on the MuJoCo core
# (docs/mujoco.md, "Learned runs in MuJoCo"), on the same seeds as the run's default report
# docs/results/sim-to-sim-learned/end-to-end-factory-4-s0.
#
#   hhamr eval --preset sim-to-sim-learned-inflation-end-to-end \
#       --out docs/results/sim-to-sim-learned/end-to-end-factory-4-s0-inflation
#
# contact_inflation is a field of the baseline's controller config, which a run folder's
# controller takes as an override (policies.registry.load_run). The end-to-end policy drives one
# robot from its raw observation and the baseline drives the others: the override reaches the
# baseline's robots only. The rates are those of configs/controllers/baseline-contact.yaml; as
# in sim-to-sim-learned-inflation.yaml (the motivation run), the bumper back-off of that preset
# is not added.
description: >-
  The learned end-to-end run end-to-end-factory-4-s0 with contact_inflation (the localiser's
  position std grows 0.4 m and its heading std 0.5 rad per second of bumper contact, as in
  baseline-contact.yaml; no bumper back-off) on the 2D numba core and on the MuJoCo rigid-body
  core, same seeds and worlds.
scenario: factory-4
seeds: 10
minutes: 10
seed: 0
controllers:
  - label: end-to-end-inflation@2d
    controller: docs/results/runs/end-to-end-factory-4-s0
    physics: 2d
    kwargs:
      contact_inflation: {position_rate: 0.4, heading_rate: 0.5}
  - label: end-to-end-inflation@mujoco
    controller: docs/results/runs/end-to-end-factory-4-s0
    physics: mujoco
    kwargs:
      contact_inflation: {position_rate: 0.4, heading_rate: 0.5}
