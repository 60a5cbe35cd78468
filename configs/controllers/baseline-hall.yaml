# The baseline controller for halls of any size (hall-gen-<N>): baseline-queue.yaml (the
# coordination of earlier versions, whose plan reads the dock's queue level) with tactic slots
# that grow with the team and the docks (baseline/coordination-hall.yaml), e.g.
#   hhamr run --scenario hall-gen-64 --controller-arg config=configs/controllers/baseline-hall.yaml
# At 4 robots and one dock it is baseline-queue.yaml exactly (hhamr bench scale's "fixed" slots).
# The paper's coordination (baseline.yaml) with scaling slots is not written yet.
extends: baseline-queue.yaml
coordination: baseline/coordination-hall.yaml
