# The hall controller of earlier versions: baseline-queue.yaml (the coordination of earlier
# versions, whose plan reads the dock's queue level) with tactic slots that grow with the team
# and the docks (baseline/coordination-hall.yaml), every robot heading for the dock with the most
# freight waiting and the last box listed for its freight type. At 4 robots and one dock it is
# baseline-queue.yaml exactly. The hall controller is baseline-hall.yaml.
extends: baseline-queue.yaml
coordination: baseline/coordination-hall.yaml
