# The budget extension of configs/eval/learned-study-busy-select.yaml: the same five runs of
# configs/train/motivation-busy-factory-4-select.yaml, each continued by 200 k decisions
# (hhamr train --resume RUN --timesteps 200000: 300 k decisions in all, 3x the preset's budget;
# the selection rounds continue every 20 k decisions, 15 in all), their selected policy
# (RUN/best: the round with the highest validation throughput over the whole run) against the
# hand-crafted controller on the same 16 held-out episodes of 10 simulated minutes (batch seed
# 1000) as the study's other busy-factory-4 reports. The runs' validation rounds are the budget
# curve (python -m train.reporting.budget, docs/results/learned-study/budget-curve).
#
#   hhamr eval --preset configs/eval/learned-study-busy-select-300k.yaml \
#       --out docs/results/learned-study/busy-factory-4-select-300k
description: >-
  Emergent (the paper's hand-crafted motivations) against the learned motivations of the
  checkpoint-selection preset at 3x its budget (5 training seeds, 300 k decisions each, the
  policy selected on validation throughput), on busy-factory-4.
scenario: busy-factory-4
seeds: 16
minutes: 10
seed: 1000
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
