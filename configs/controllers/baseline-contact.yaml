# The baseline controller with odometry distrusted during bumper contacts: while a robot's
# bumper is pressed, its localiser's position and heading std grow with time in contact, so
# that landmark detections are accepted again after its wheels skidded or it was pushed (which
# its wheel encoders do not see). Everything else is baseline.yaml. Our choice, for rigid-body
# physics (MuJoCo); on the 2D core a push-out is motion its odometry reads. Measured in
# docs/mujoco.md ("The baseline in MuJoCo"); every field is documented in
# policies/baseline/controller.py (BaselineConfig, ContactInflationConfig).
extends: baseline.yaml
contact_inflation: {position_rate: 0.4, heading_rate: 0.5}
