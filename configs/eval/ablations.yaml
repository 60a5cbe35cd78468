# The comparison the paper leaves for future work (ROBOT2013, section 3.2): which composition
# function fuses the behaviours best, what the fatigue factor buys and what it should weight,
# and what the group coordination of section 5 (plan from freight arriving, three tactics, the
# always-filled charging slot) buys over the coordination of earlier versions.
#
#   hhamr eval --scenario factory-4 --preset configs/eval/ablations.yaml --seeds 10 --minutes 30
#
# The first controller is the reference of the paired differences: the baseline with the paper's
# coordination, configs/controllers/baseline-paper.yaml (plan from freight arriving, three
# tactics, the reception tactic's charging slot always filled; fatigue weighting the
# motivation), which fuses the navigation submissions (go_to_dock, go_to_box, go_to_charger,
# go_to_stock, go_to_dispatch, go_to_parking) with eq. (3), the composition table, and every
# other submission with eq. (1). Every row names its controller file, so the report reproduces
# whatever the default controller is. Each composition ablation replaces the function of every
# submission; `fatigue: false` disables every fatigue factor (paper 3.2, Figure 4) and keeps
# the composition; fatigue-on-contribution weights the contribution instead of the motivation
# (the reference is the motivation weighting); threshold-charging fills the reception tactic's
# charging slot only below the charging threshold; queue-plan is the coordination of earlier
# versions (baseline/coordination.yaml: queue-level plan, identical reception and standard slots,
# threshold charging) on the same controller, so that only the coordination differs.
# Cost: about 40 s per controller on an idle core (10 envs x 18000 steps), 9 controllers; the
# rows that decide the default controller come first.
description: >-
  Ablations of the baseline: composition functions (equation 1, equation 3, winner-take-all,
  clipped weighted sum, softmax), the fatigue factor off or weighting the motivation instead of
  the contribution, threshold-only charging, and the coordination of earlier versions. The
  reference `eq3-table` is the baseline with the paper's coordination (baseline-paper.yaml: eq. 3
  on the navigation submissions, eq. 1 elsewhere, fatigue weighting the motivation).
scenario: factory-4
seeds: 10
minutes: 30
controllers:
  - label: eq3-table
    controller: baseline
    kwargs: {config: configs/controllers/baseline-paper.yaml}
  - label: queue-plan
    controller: baseline
    kwargs: {config: configs/controllers/baseline-paper.yaml, coordination: baseline/coordination.yaml}
  - label: fatigue-on-contribution
    controller: baseline
    kwargs: {config: configs/controllers/baseline-paper.yaml, fatigue: {weights: contribution}}
  - label: threshold-charging
    controller: baseline
    kwargs: {config: configs/controllers/baseline-paper.yaml, coordination: baseline/coordination-threshold.yaml}
  - label: no-fatigue
    controller: baseline
    kwargs: {config: configs/controllers/baseline-paper.yaml, fatigue: false}
  - label: eq1-weighted-mean
    controller: baseline
    kwargs: {config: configs/controllers/baseline-paper.yaml, composition: weighted_mean}
  - label: winner-take-all
    controller: baseline
    kwargs: {config: configs/controllers/baseline-paper.yaml, composition: winner_take_all}
  - label: softmax
    controller: baseline
    kwargs: {config: configs/controllers/baseline-paper.yaml, composition: softmax}
  - label: clipped-weighted-sum
    controller: baseline
    kwargs: {config: configs/controllers/baseline-paper.yaml, composition: clipped_weighted_sum}
