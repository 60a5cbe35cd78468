# The ablations of configs/eval/learned-study-busy-ablations.yaml with a third training seed
# (2) per variant and of the full preset: 3 seeds each, the same 16 held-out episodes of 10
# simulated minutes (batch seed 1000). What an option bought is the full preset minus its
# ablation, paired on the episodes (summary-vs-full.json; reference motivation-busy).
#
#   hhamr eval --preset configs/eval/learned-study-busy-ablations-3-seeds.yaml \
#       --out docs/results/learned-study/busy-factory-4-ablations-3-seeds
#
# The shipped report was made without running the seeds 0 and 1 again: the four seed-2
# variants were evaluated in one call (busy-factory-4-ablations-3-seeds/seed-2, the same
# scenario, seeds, minutes and batch seed) and joined by python -m train.stats join with
# busy-factory-4-ablations (seeds 0, 1) and busy-factory-4 (motivation-busy-s2); each
# controller runs the same episodes whatever else is in the call.
description: >-
  What each option of the learned-motivation interface buys on busy-factory-4: the preset with
  one option switched off (additive term, rich observation, gSDE, the long horizon), 3
  training seeds each, against the full preset's same seeds and the hand-crafted controller.
scenario: busy-factory-4
seeds: 16
minutes: 10
seed: 1000
headline: throughput_per_hour
reference_method: hand-crafted
controllers:
  - label: hand-crafted
    controller: baseline
    kwargs: {config: docs/results/runs/motivation-busy-factory-4-s0/controller/baseline.yaml}
    method: hand-crafted
  - {label: motivation-busy-s0, controller: docs/results/runs/motivation-busy-factory-4-s0, method: motivation-busy}
  - {label: motivation-busy-s1, controller: docs/results/runs/motivation-busy-factory-4-s1, method: motivation-busy}
  - {label: motivation-busy-s2, controller: docs/results/runs/motivation-busy-factory-4-s2, method: motivation-busy}
  - {label: no-additive-s0, controller: docs/results/runs/motivation-busy-factory-4-no-additive-s0, method: no-additive}
  - {label: no-additive-s1, controller: docs/results/runs/motivation-busy-factory-4-no-additive-s1, method: no-additive}
  - {label: no-additive-s2, controller: docs/results/runs/motivation-busy-factory-4-no-additive-s2, method: no-additive}
  - {label: no-rich-s0, controller: docs/results/runs/motivation-busy-factory-4-no-rich-s0, method: no-rich}
  - {label: no-rich-s1, controller: docs/results/runs/motivation-busy-factory-4-no-rich-s1, method: no-rich}
  - {label: no-rich-s2, controller: docs/results/runs/motivation-busy-factory-4-no-rich-s2, method: no-rich}
  - {label: no-sde-s0, controller: docs/results/runs/motivation-busy-factory-4-no-sde-s0, method: no-sde}
  - {label: no-sde-s1, controller: docs/results/runs/motivation-busy-factory-4-no-sde-s1, method: no-sde}
  - {label: no-sde-s2, controller: docs/results/runs/motivation-busy-factory-4-no-sde-s2, method: no-sde}
  - {label: short-horizon-s0, controller: docs/results/runs/motivation-busy-factory-4-short-horizon-s0, method: short-horizon}
  - {label: short-horizon-s1, controller: docs/results/runs/motivation-busy-factory-4-short-horizon-s1, method: short-horizon}
  - {label: short-horizon-s2, controller: docs/results/runs/motivation-busy-factory-4-short-horizon-s2, method: short-horizon}
