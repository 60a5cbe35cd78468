# The shipped behaviours (behaviours.yaml) plus a bumper back-off in every navigation
# submission: while a robot's bumper is pressed, and for a second after, it backs away from the
# contact and turns the end in contact away from it (policies/baseline/contact.py,
# `bumper_back_off`, defined in behaviours-contact-order.yaml), instead of pressing on. Our
# choice, for rigid-body physics (MuJoCo), where a robot pressing against a wall or a teammate
# skids and creeps on its wheels without its encoders seeing it (docs/mujoco.md, "The baseline
# in MuJoCo"); on the 2D core a push-out separates the robots. Run by the preset
# configs/controllers/baseline-contact.yaml; absent from every other shipped controller.
#
# The behaviours below are those of core.yaml and missions/dispatching_objects.yaml, unchanged,
# declared again after the back-off (see behaviours-contact-order.yaml for why);
# tests/policies/test_bumper_back_off.py checks that they still equal the shipped ones.
extends: behaviours-contact-order.yaml
name: baseline-warehouse-contact

behaviours:
  go_dock:
    type: seek_goal
    params: {target: dock, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6, tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  go_box:
    type: seek_goal
    params: {target: box, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6, tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  go_charger:
    type: seek_goal
    params: {target: charger, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6, tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  go_parking:
    type: seek_goal
    params: {target: parking, speed: 0.3, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6, tolerance: 0.3}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  go_dispatch:
    type: seek_goal
    params: {target: dispatch, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6, tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  avoid:
    type: avoid_obstacle
    params: {safe_distance: 0.35, stop_distance: 0.08, speed: 0.2, turn_speed: 1.2}
  hold:
    type: stop
  go_stock:
    type: seek_goal
    params: {target: stock, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6, tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}

# Navigation submissions: the back-off first, then the core's five behaviours with the core's
# composition table. Rows and columns: back-off, displacement, avoidance, landmark following,
# wander, gripper. The back-off is disjoint with displacement, avoidance, landmark following and
# wander (0 in its column: while it is the most motivated, only it moves the robot); where
# another behaviour is the most motivated (the back-off fading out) it takes part with its
# weight (1 in its row).
submissions:
  go_to_dock:
    behaviours: [bump, go_dock, avoid, landmarks, wander, grip_open]
    table: &contact_nav_table
      - [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
      - [0.0, 1.0, 0.6, 0.5, 0.0, 1.0]
      - [0.0, 1.0, 1.0, 1.0, 1.0, 1.0]
      - [0.0, 0.6, 0.3, 1.0, 0.5, 1.0]
      - [0.0, 0.0, 0.5, 0.0, 1.0, 1.0]
      - [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
  go_to_box:
    behaviours: [bump, go_box, avoid, landmarks, wander, grip_close]
    table: *contact_nav_table
  go_to_charger:
    behaviours: [bump, go_charger, avoid, landmarks, wander, grip_close]
    table: *contact_nav_table
  go_to_dispatch:
    behaviours: [bump, go_dispatch, avoid, landmarks, wander, grip_close]
    table: *contact_nav_table
  go_to_parking:
    behaviours: [bump, go_parking, avoid, landmarks, wander, grip_close]
    table: *contact_nav_table
  go_to_stock:
    behaviours: [bump, go_stock, avoid, landmarks, wander, grip_open]
    table: *contact_nav_table
