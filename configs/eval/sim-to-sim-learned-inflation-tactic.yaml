# Sim-to-sim: the shipped learned tactic run (trained on the 2D core) with the contact
# preset's localisation, contact_inflation, on the 2D core and on the MuJoCo core
# (docs/mujoco.md, "Learned runs in MuJoCo"), on the same seeds as the run's default report
# docs/results/sim-to-sim-learned/tactic-factory-4-s0.
#
#   hhamr eval --preset sim-to-sim-learned-inflation-tactic \
#       --out docs/results/sim-to-sim-learned/tactic-factory-4-s0-inflation
#
# contact_inflation is a field of the baseline's controller config, which a run folder's
# controller takes as an override (policies.registry.load_run). The tactic policy assigns the
# missions; the baseline under it (perception, localisation, behaviours) takes the override. The
# rates are those of configs/controllers/baseline-contact.yaml; as in sim-to-sim-learned-
# inflation.yaml (the motivation run), the bumper back-off of that preset is not added.
description: >-
  The learned tactic run tactic-factory-4-s0 with contact_inflation (the localiser's
  position std grows 0.4 m and its heading std 0.5 rad per second of bumper contact, as in
  baseline-contact.yaml; no bumper back-off) on the 2D numba core and on the MuJoCo rigid-body
  core, same seeds and worlds.
scenario: factory-4
seeds: 10
minutes: 10
seed: 0
controllers:
  - label: tactic-inflation@2d
    controller: docs/results/runs/tactic-factory-4-s0
    physics: 2d
    kwargs:
      contact_inflation: {position_rate: 0.4, heading_rate: 0.5}
  - label: tactic-inflation@mujoco
    controller: docs/results/runs/tactic-factory-4-s0
    physics: mujoco
    kwargs:
      contact_inflation: {position_rate: 0.4, heading_rate: 0.5}
