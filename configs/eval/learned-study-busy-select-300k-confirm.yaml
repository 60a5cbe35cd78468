# Confirmation of configs/eval/learned-study-busy-select-300k.yaml on fresh episodes, at the
# study's target of >= 80 evaluation episodes per controller: the same controllers (the
# hand-crafted reference and the five 300 k-decision runs' selected policies) on 80 episodes of
# 10 simulated minutes with batch seed 2000, which none of the runs trained or validated on and
# no earlier report of the study used. One comparison, set before it ran (after the 16-episode
# report): motivation-busy-select-300k against hand-crafted on throughput per hour; it enters
# the study's Holm family as every other comparison does.
#
#   hhamr eval --preset configs/eval/learned-study-busy-select-300k-confirm.yaml \
#       --out docs/results/learned-study/busy-factory-4-select-300k-confirm
#
# docs/results/learned-study/busy-factory-4-select-300k-confirm was made as two calls with the
# controllers split (part-1: hand-crafted, s0, s1; part-2: s2, s3, s4; the same scenario, seeds,
# minutes and batch seed), to use both cores, and joined with
# python -m train.stats join (results.csv, summary.json beside it); each controller runs the
# same episodes whatever else is in the call.
description: >-
  The 300 k-decision learned motivations (5 training seeds, selected policies) against the
  hand-crafted motivations on 80 fresh episodes of busy-factory-4: a confirmation of the
  16-episode report.
scenario: busy-factory-4
seeds: 80
minutes: 10
seed: 2000
headline: throughput_per_hour
reference_method: hand-crafted
controllers:
  - label: hand-crafted
    controller: baseline
    kwargs: {config: docs/results/runs/motivation-busy-factory-4-select-s0/controller/baseline.yaml}
    method: hand-crafted
  - {label: select-300k-s0, controller: docs/results/runs/resumed-300k/motivation-busy-factory-4-select-s0/best, method: motivation-busy-select-300k}
  - {label: select-300k-s1, controller: docs/results/runs/resumed-300k/motivation-busy-factory-4-select-s1/best, method: motivation-busy-select-300k}
  - {label: select-300k-s2, controller: docs/results/runs/resumed-300k/motivation-busy-factory-4-select-s2/best, method: motivation-busy-select-300k}
  - {label: select-300k-s3, controller: docs/results/runs/resumed-300k/motivation-busy-factory-4-select-s3/best, method: motivation-busy-select-300k}
  - {label: select-300k-s4, controller: docs/results/runs/resumed-300k/motivation-busy-factory-4-select-s4/best, method: motivation-busy-select-300k}
