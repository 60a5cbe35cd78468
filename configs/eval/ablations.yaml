# The comparison the paper leaves for future work (ROBOT2013, section 3.2): which composition
# function fuses the behaviours best, and what the fatigue factor buys.
#
#   hhamr eval --scenario factory-4 --preset configs/eval/ablations.yaml --seeds 10 --minutes 30
#
# The first controller is the reference of the paired differences: the shipped baseline, which
# fuses the navigation submissions (go_to_dock, go_to_box, go_to_charger, go_to_parking) with
# eq. (3), the composition table, and every other submission with eq. (1). Each composition
# ablation replaces the function of every submission; `fatigue: false` disables every fatigue
# factor (paper 3.2, Figure 4) and keeps the baseline's composition.
description: >-
  Ablations of the baseline: composition functions (equation 1, equation 3, winner-take-all,
  clipped weighted sum, softmax) and the fatigue factor on or off, the comparison the paper
  left for future work. The reference `eq3-table` is the shipped baseline (eq. 3 on the
  navigation submissions, eq. 1 elsewhere, fatigue on).
scenario: factory-4
seeds: 10
minutes: 30
controllers:
  - label: eq3-table
    controller: baseline
  - label: eq1-weighted-mean
    controller: baseline
    kwargs: {composition: weighted_mean}
  - label: winner-take-all
    controller: baseline
    kwargs: {composition: winner_take_all}
  - label: clipped-weighted-sum
    controller: baseline
    kwargs: {composition: clipped_weighted_sum}
  - label: softmax
    controller: baseline
    kwargs: {composition: softmax}
  - label: no-fatigue
    controller: baseline
    kwargs: {fatigue: false}
