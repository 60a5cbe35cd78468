# Dispatching objects (merchandise dispatch, paper 5.1): stored freight from the boxes to the
# dispatch area. Our mission: the paper names the plan state ("merchandise dispatch") but gives no
# mission for it. This file adds it to the core (extends: it keeps every behaviour, submission and
# mission of ../core.yaml, in their order, and appends these).
#
# The sites are the percept roles `stock` (the box to take stored freight from: the fullest box
# that holds any, policies/baseline/relocation.py) and `dispatch` (the dispatch area, shared with
# Freight Reception's cross-docking, whose submissions go_to_dispatch / hand_over / exit_dispatch
# of the core this mission reuses). The state machine is the pattern of Freight Reception (paper
# 5.4) between a box and the dispatch area: go to the box holding stock (or wait while none
# does), adjust, pick, back out, go to the dispatch area, hand over, back out, in a loop. The
# controller file that runs it names it in roles.relocation_mission and its states in
# roles.relocation_submissions (configs/controllers/baseline.yaml).
extends: ../core.yaml
name: baseline-warehouse-dispatching

behaviours:
  go_stock:
    type: seek_goal
    params: {target: stock, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6, tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  align_stock:
    type: align_heading
    params: {site: stock, turn_gain: 2.0, max_turn: 1.0, full_error: 0.3}
  approach_stock:
    type: approach_site
    params: {site: stock, speed: 0.1, slow_radius: 0.25, max_heading_error: 0.4}
    fatigue: {rise_time: 0.3, fatigue_time: 20.0, fall_time: 2.0, block_time: 3.0}

# Navigation submissions fuse like the core's (the composition table of go_to_dock: rows and
# columns displacement, avoidance, landmark following, wander, gripper).
submissions:
  go_to_stock:
    behaviours: [go_stock, avoid, landmarks, wander, grip_open]
    composition: composition_table
    table: &nav_table
      - [1.0, 0.6, 0.5, 0.0, 1.0]
      - [1.0, 1.0, 1.0, 1.0, 1.0]
      - [0.6, 0.3, 1.0, 0.5, 1.0]
      - [0.0, 0.5, 0.0, 1.0, 1.0]
      - [1.0, 1.0, 1.0, 1.0, 1.0]
    accomplishment: {function: approach, params: {input: stock_distance, distance: 8.0}}
  wait_for_stock:
    behaviours: [hold, avoid, grip_open]
    accomplishment: {function: constant, params: {level: 0.0}}
  adjust_stock:
    behaviours: [align_stock, grip_open]
    accomplishment: {function: below, params: {input: stock_heading_abs_error, threshold: 0.1}}
  pick_from_box:
    behaviours: [align_stock, approach_stock, grip_close]
    accomplishment: {function: percept, params: {input: loaded}}
  exit_stock:
    behaviours: [back_out, grip_close]
    accomplishment: {function: elapsed, params: {duration: 2.0}}

missions:
  dispatching_objects:
    initial: go_to_stock
    states:
      go_to_stock: go_to_stock
      wait_for_stock: wait_for_stock
      adjust_stock: adjust_stock
      pick_from_box: pick_from_box
      exit_stock: exit_stock
      go_to_dispatch: go_to_dispatch
      hand_over: hand_over
      exit_dispatch: exit_dispatch
    transitions:
      - {from: go_to_stock, to: go_to_dispatch, condition: above, params: {input: loaded, threshold: 0.5}}
      - {from: go_to_stock, to: wait_for_stock, condition: is_false, params: {input: stock_available}}
      - {from: go_to_stock, to: adjust_stock, condition: below, params: {input: stock_distance, threshold: 0.12}}
      - {from: go_to_stock, to: adjust_stock, condition: below, params: {input: stock_goal_distance, threshold: 0.4}}
      - {from: wait_for_stock, to: go_to_stock, condition: is_true, params: {input: stock_available}}
      - {from: adjust_stock, to: pick_from_box, condition: below, params: {input: stock_heading_abs_error, threshold: 0.1}}
      - {from: adjust_stock, to: go_to_stock, condition: after, params: {duration: 10.0}}
      - {from: pick_from_box, to: exit_stock, condition: above, params: {input: loaded, threshold: 0.5}}
      - {from: pick_from_box, to: exit_stock, condition: after, params: {duration: 25.0}}
      - {from: exit_stock, to: go_to_dispatch, condition: after, params: {duration: 2.0}}
      - {from: go_to_dispatch, to: go_to_stock, condition: below, params: {input: loaded, threshold: 0.5}}
      - {from: go_to_dispatch, to: hand_over, condition: below, params: {input: dispatch_distance, threshold: 0.12}}
      - {from: go_to_dispatch, to: hand_over, condition: below, params: {input: dispatch_goal_distance, threshold: 0.4}}
      - {from: hand_over, to: exit_dispatch, condition: below, params: {input: loaded, threshold: 0.5}}
      - {from: hand_over, to: exit_dispatch, condition: after, params: {duration: 25.0}}
      - {from: exit_dispatch, to: go_to_stock, condition: after, params: {duration: 2.0}}
