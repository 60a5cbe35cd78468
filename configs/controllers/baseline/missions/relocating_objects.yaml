# Relocating objects (paper 5.3: "load collection in a given box to move it to another"): a box
# that is full or nearly full for its type hands freight to an overflow box that accepts it.
# This file adds the mission to the shipped behaviours file (extends: it keeps every behaviour,
# submission and mission of baseline/behaviours.yaml, in their order, and appends these).
#
# The sites are the percept roles of policies/baseline/relocation.py: `full_box` (the fullest
# box at or above the controller's overflow_fill_level whose overflow box has room) and
# `overflow` (the emptiest overflow box with room for the carried type). The state machine is
# the pattern of Freight Reception (paper 5.4) between those two boxes: go to the full box (or
# wait while no box needs relieving), adjust, pick, back out, go to the overflow box, drop, back
# out, in a loop. The controller file that runs it names the submissions in
# roles.box_relocation_submissions and the two navigation submissions in roles.navigation
# (configs/controllers/baseline-overflow.yaml).
extends: ../behaviours.yaml
name: baseline-warehouse-relocation

behaviours:
  go_full_box:
    type: seek_goal
    params: {target: full_box, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6, tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  go_overflow:
    type: seek_goal
    params: {target: overflow, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6, tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  align_full_box:
    type: align_heading
    params: {site: full_box, turn_gain: 2.0, max_turn: 1.0, full_error: 0.3}
  approach_full_box:
    type: approach_site
    params: {site: full_box, speed: 0.1, slow_radius: 0.25, max_heading_error: 0.4}
    fatigue: {rise_time: 0.3, fatigue_time: 20.0, fall_time: 2.0, block_time: 3.0}
  align_overflow:
    type: align_heading
    params: {site: overflow, turn_gain: 2.0, max_turn: 1.0, full_error: 0.3}
  approach_overflow:
    type: approach_site
    params: {site: overflow, speed: 0.1, slow_radius: 0.25, max_heading_error: 0.4}
    fatigue: {rise_time: 0.3, fatigue_time: 20.0, fall_time: 2.0, block_time: 3.0}

# Navigation submissions fuse like the shipped ones (the composition table of go_to_dock: rows
# and columns displacement, avoidance, landmark following, wander, gripper).
submissions:
  go_to_full_box:
    behaviours: [go_full_box, avoid, landmarks, wander, grip_open]
    composition: composition_table
    table: &nav_table
      - [1.0, 0.6, 0.5, 0.0, 1.0]
      - [1.0, 1.0, 1.0, 1.0, 1.0]
      - [0.6, 0.3, 1.0, 0.5, 1.0]
      - [0.0, 0.5, 0.0, 1.0, 1.0]
      - [1.0, 1.0, 1.0, 1.0, 1.0]
    accomplishment: {function: approach, params: {input: full_box_distance, distance: 8.0}}
  wait_for_full_box:
    behaviours: [hold, avoid, grip_open]
    accomplishment: {function: constant, params: {level: 0.0}}
  adjust_full_box:
    behaviours: [align_full_box, grip_open]
    accomplishment: {function: below, params: {input: full_box_heading_abs_error, threshold: 0.1}}
  pick_from_full_box:
    behaviours: [align_full_box, approach_full_box, grip_close]
    accomplishment: {function: percept, params: {input: loaded}}
  exit_full_box:
    behaviours: [back_out, grip_close]
    accomplishment: {function: elapsed, params: {duration: 2.0}}
  go_to_overflow:
    behaviours: [go_overflow, avoid, landmarks, wander, grip_close]
    composition: composition_table
    table: *nav_table
    accomplishment: {function: approach, params: {input: overflow_distance, distance: 8.0}}
  drop_in_overflow:
    behaviours: [align_overflow, approach_overflow, grip_open]
    accomplishment: {function: percept, params: {input: unloaded}}
  exit_overflow:
    behaviours: [back_out, grip_open]
    accomplishment: {function: elapsed, params: {duration: 2.0}}

missions:
  relocating_objects:
    initial: go_to_full_box
    states:
      go_to_full_box: go_to_full_box
      wait_for_full_box: wait_for_full_box
      adjust_full_box: adjust_full_box
      pick_from_full_box: pick_from_full_box
      exit_full_box: exit_full_box
      go_to_overflow: go_to_overflow
      drop_in_overflow: drop_in_overflow
      exit_overflow: exit_overflow
    transitions:
      # a robot that already carries freight takes it to the overflow box first
      - {from: go_to_full_box, to: go_to_overflow, condition: above, params: {input: loaded, threshold: 0.5}}
      - {from: go_to_full_box, to: wait_for_full_box, condition: is_false, params: {input: relocation_available}}
      - {from: go_to_full_box, to: adjust_full_box, condition: below, params: {input: full_box_distance, threshold: 0.12}}
      - {from: go_to_full_box, to: adjust_full_box, condition: below, params: {input: full_box_goal_distance, threshold: 0.4}}
      - {from: wait_for_full_box, to: go_to_full_box, condition: is_true, params: {input: relocation_available}}
      - {from: wait_for_full_box, to: go_to_overflow, condition: above, params: {input: loaded, threshold: 0.5}}
      - {from: adjust_full_box, to: pick_from_full_box, condition: below, params: {input: full_box_heading_abs_error, threshold: 0.1}}
      - {from: adjust_full_box, to: go_to_full_box, condition: after, params: {duration: 10.0}}
      - {from: pick_from_full_box, to: exit_full_box, condition: above, params: {input: loaded, threshold: 0.5}}
      - {from: pick_from_full_box, to: exit_full_box, condition: after, params: {duration: 25.0}}
      - {from: exit_full_box, to: go_to_overflow, condition: after, params: {duration: 2.0}}
      - {from: go_to_overflow, to: go_to_full_box, condition: below, params: {input: loaded, threshold: 0.5}}
      - {from: go_to_overflow, to: drop_in_overflow, condition: below, params: {input: overflow_distance, threshold: 0.12}}
      - {from: go_to_overflow, to: drop_in_overflow, condition: below, params: {input: overflow_goal_distance, threshold: 0.4}}
      - {from: drop_in_overflow, to: exit_overflow, condition: below, params: {input: loaded, threshold: 0.5}}
      - {from: drop_in_overflow, to: exit_overflow, condition: after, params: {duration: 25.0}}
      - {from: exit_overflow, to: go_to_full_box, condition: after, params: {duration: 2.0}}
