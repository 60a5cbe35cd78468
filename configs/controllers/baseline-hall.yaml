# The baseline controller for halls of any size (hall-gen-<N>, longhall-gen-<N>): the default
# (baseline.yaml: the paper's coordination) with tactic slots that grow with the team and the
# docks (baseline/coordination-paper-hall.yaml), and each robot serving the nearest dock with
# freight waiting, the nearest box that accepts its load and is not full, and the nearest box
# with stock to dispatch from (sites:, BaselineConfig.sites; the defaults send the whole team to
# one dock and one box per freight type), e.g.
#   hhamr run --scenario longhall-gen-64 --controller-arg config=configs/controllers/baseline-hall.yaml
# At 4 robots, one dock and one box per freight type it is baseline.yaml's controller (its
# communication aside: the whole hall, not 40 m).
# The earlier hall controller (the queue-level coordination, coordination-hall.yaml) is
# baseline-hall-queue.yaml.
extends: baseline.yaml
coordination: baseline/coordination-paper-hall.yaml
sites: {dock: nearest_waiting, box: nearest_open, stock: nearest_stocked}
