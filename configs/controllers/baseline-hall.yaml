# The baseline controller for halls of any size (hall-gen-<N>): baseline.yaml with the group
# coordination whose tactic slots grow with the team and the docks
# (baseline/coordination-hall.yaml), e.g.
#   hhamr run --scenario hall-gen-64 --controller-arg config=configs/controllers/baseline-hall.yaml
extends: baseline.yaml
coordination: baseline/coordination-hall.yaml
