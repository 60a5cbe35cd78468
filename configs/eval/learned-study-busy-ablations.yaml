# Ablations of the learned-motivation preset on busy-factory-4
# (configs/train/motivation-busy-factory-4.yaml): each option of the interface set up to win
# switched off in turn, 2 training seeds each (0, 1) at the same 100 k-decision budget,
# against the full preset's runs of the same seeds and the hand-crafted controller:
#   - no-additive: configs/train/motivation-busy-factory-4-no-additive.yaml (gain only);
#   - no-rich: ...-no-rich.yaml (the belief state only);
#   - no-sde: ...-no-sde.yaml (white Gaussian exploration);
#   - short-horizon: ...-short-horizon.yaml (gamma 0.9 per 1 s decision, ~10 s).
# What an option bought is the full preset minus its ablation, paired on the episodes (the
# summary's methods compared with reference motivation-busy):
#   python -m train.stats docs/results/learned-study/busy-factory-4-ablations/results.csv \
#       --headline throughput_per_hour --reference motivation-busy \
#       --method motivation-busy=motivation-busy-s0,motivation-busy-s1 \
#       --method no-additive=no-additive-s0,no-additive-s1 ... \
#       --out docs/results/learned-study/busy-factory-4-ablations/summary-vs-full.json
# Two seeds per variant is what the time there was allowed: a variant's t interval over two
# seeds is wide (t(1) = 12.7), so the summary can show a direction, rarely a verdict.
# The same 16 held-out episodes of 10 simulated minutes (batch seed 1000) as the study's
# busy-factory-4 report.
#
#   hhamr eval --preset configs/eval/learned-study-busy-ablations.yaml \
#       --out docs/results/learned-study/busy-factory-4-ablations
description: >-
  What each option of the learned-motivation interface buys on busy-factory-4: the preset with
  one option switched off (additive term, rich observation, gSDE, the long horizon), 2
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
  - {label: no-additive-s0, controller: docs/results/runs/motivation-busy-factory-4-no-additive-s0, method: no-additive}
  - {label: no-additive-s1, controller: docs/results/runs/motivation-busy-factory-4-no-additive-s1, method: no-additive}
  - {label: no-rich-s0, controller: docs/results/runs/motivation-busy-factory-4-no-rich-s0, method: no-rich}
  - {label: no-rich-s1, controller: docs/results/runs/motivation-busy-factory-4-no-rich-s1, method: no-rich}
  - {label: no-sde-s0, controller: docs/results/runs/motivation-busy-factory-4-no-sde-s0, method: no-sde}
  - {label: no-sde-s1, controller: docs/results/runs/motivation-busy-factory-4-no-sde-s1, method: no-sde}
  - {label: short-horizon-s0, controller: docs/results/runs/motivation-busy-factory-4-short-horizon-s0, method: short-horizon}
  - {label: short-horizon-s1, controller: docs/results/runs/motivation-busy-factory-4-short-horizon-s1, method: short-horizon}
