# The baseline controller with the behaviours file next to this one; every other field
# (localisation, coordination, planner, roles) is the shipped baseline's.
extends: baseline
behaviours: behaviours.yaml
