# The baseline controller for rigid-body physics (MuJoCo): the default (baseline.yaml) with two
# changes for bumper contacts, each absent from every other shipped controller:
# - behaviours: baseline/behaviours-contact.yaml, the shipped behaviours plus a bumper back-off
#   in every navigation submission (policies/baseline/contact.py): on a contact the robot backs
#   away and turns the end in contact away from it for a second, fatigue-limited, instead of
#   pressing on;
# - contact_inflation: while the bumper is pressed, the localiser's position and heading std
#   grow with time in contact, so that landmark detections pass the innovation gate again after
#   its wheels skidded or it was pushed (which its wheel encoders do not see).
# Everything else is baseline.yaml. Our choice; on the 2D core a push-out separates the robots
# and is motion its odometry reads. Measured in docs/mujoco.md ("The baseline in MuJoCo"); every
# field is documented in policies/baseline/controller.py (BaselineConfig,
# ContactInflationConfig).
extends: baseline.yaml
behaviours: baseline/behaviours-contact.yaml
contact_inflation: {position_rate: 0.4, heading_rate: 0.5}
