# The learned-motivation study on busy-factory-4 with checkpoint selection and the annealed
# penalty (configs/train/motivation-busy-factory-4-select.yaml): the same interface, reward,
# PPO settings and 100 k-decision budget as configs/train/motivation-busy-factory-4.yaml, plus
#   - checkpoint selection on the headline: 5 rounds (every 20 k decisions) of 32 held-out
#     warehouse episodes of 5 minutes (batch seed seed + 1,000,000), best/ the round with the
#     highest mean throughput per hour;
#   - a penalty toward the hand-crafted action, weight 0.1 annealed to 0 over 50 k decisions.
# Methods (train.stats: IQM, crossed bootstrap over training seeds x episodes, paired t and
# Wilcoxon over training seeds, Holm across the comparisons):
#   - hand-crafted: the paper's motivation functions with the controller config the runs were
#     trained inside (the reference; the same rows as docs/results/learned-study/busy-factory-4);
#   - motivation-busy-select: the selected policy (RUN/best) of training seeds 0-4;
#   - motivation-busy-select-final: the final policy (RUN/model.zip) of the same runs, so that
#     selected - final is what the selection bought;
#   - control-motivation-busy-select: the hand-crafted motivations through the same interface.
# The same 16 held-out episodes of 10 simulated minutes (batch seed 1000) as the study's
# busy-factory-4 report, so the final policies pair with the seeds of the preset without the
# penalty (docs/results/learned-study/busy-factory-4) episode by episode.
#
#   hhamr eval --preset configs/eval/learned-study-busy-select.yaml \
#       --out docs/results/learned-study/busy-factory-4-select
description: >-
  Emergent (the paper's hand-crafted motivations) against learned motivations trained with
  checkpoint selection on throughput and an annealed penalty toward the hand-crafted action
  (5 training seeds, selected and final policies), and the hand-crafted decisions through the
  learned interface, on busy-factory-4.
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
  - {label: select-s0, controller: docs/results/runs/motivation-busy-factory-4-select-s0/best, method: motivation-busy-select}
  - {label: select-s1, controller: docs/results/runs/motivation-busy-factory-4-select-s1/best, method: motivation-busy-select}
  - {label: select-s2, controller: docs/results/runs/motivation-busy-factory-4-select-s2/best, method: motivation-busy-select}
  - {label: select-s3, controller: docs/results/runs/motivation-busy-factory-4-select-s3/best, method: motivation-busy-select}
  - {label: select-s4, controller: docs/results/runs/motivation-busy-factory-4-select-s4/best, method: motivation-busy-select}
  - {label: final-s0, controller: docs/results/runs/motivation-busy-factory-4-select-s0, method: motivation-busy-select-final}
  - {label: final-s1, controller: docs/results/runs/motivation-busy-factory-4-select-s1, method: motivation-busy-select-final}
  - {label: final-s2, controller: docs/results/runs/motivation-busy-factory-4-select-s2, method: motivation-busy-select-final}
  - {label: final-s3, controller: docs/results/runs/motivation-busy-factory-4-select-s3, method: motivation-busy-select-final}
  - {label: final-s4, controller: docs/results/runs/motivation-busy-factory-4-select-s4, method: motivation-busy-select-final}
  - label: control-motivation-busy-select
    controller: handcrafted-via-motivation
    kwargs: {run: docs/results/runs/motivation-busy-factory-4-select-s0}
    method: control-motivation-busy-select
