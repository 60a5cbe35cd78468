# The baseline controller for halls with overflow boxes (scenario factory-4-overflow): the
# shipped baseline with the relocation mission of paper 5.3 (a box that is full or nearly full
# for its type hands freight to an overflow box that accepts it) in its behaviours and in the
# standard-movement tactic. Everything else is baseline.yaml's.
#   hhamr run --scenario factory-4-overflow --controller baseline --controller-arg config=configs/controllers/baseline-overflow.yaml
extends: baseline
behaviours: baseline/missions/relocating_objects.yaml
coordination: baseline/coordination-overflow.yaml
# a box at or above 75 % of its capacity is relieved (policies/baseline/relocation.py)
overflow_fill_level: 0.75
roles:
  navigation: {go_to_full_box: full_box, go_to_overflow: overflow}
  box_relocation_submissions: [go_to_full_box, wait_for_full_box, adjust_full_box, pick_from_full_box, exit_full_box, go_to_overflow, drop_in_overflow, exit_overflow]
