# /work/main/configs/controllers/baseline/behaviours.yaml with its extends: chain merged
name: baseline-warehouse
description: 'Displacement to site, collision avoidance and landmark following fused
  by a composition table in every navigation submission; heading alignment and a slow
  approach fused for docking; fatigue gets robots out of non-progressing displacements.

  '
imports: [hhamr_arch.basic_behaviours, policies.baseline.behaviours]
variables: {v: 0.0, w: 0.0, grip: 0.0}
initial_mission: freight_reception
behaviours:
  go_dock:
    type: seek_goal
    params: {target: dock, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6,
      tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  go_box:
    type: seek_goal
    params: {target: box, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6,
      tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  go_charger:
    type: seek_goal
    params: {target: charger, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6,
      tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  go_parking:
    type: seek_goal
    params: {target: parking, speed: 0.3, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6,
      tolerance: 0.3}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  go_dispatch:
    type: seek_goal
    params: {target: dispatch, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6,
      tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  avoid:
    type: avoid_obstacle
    params: {safe_distance: 0.35, stop_distance: 0.08, speed: 0.2, turn_speed: 1.2}
  landmarks:
    type: landmark_following
    params: {low_uncertainty: 0.08, high_uncertainty: 0.35, max_motivation: 0.9, speed: 0.25,
      reach: 1.0}
  wander:
    type: wander
    params: {motivation: 0.3, speed: 0.2, turn_std: 1.0, hold_time: 1.5}
  align_dock:
    type: align_heading
    params: {site: dock, turn_gain: 2.0, max_turn: 1.0, full_error: 0.3}
  approach_dock:
    type: approach_site
    params: {site: dock, speed: 0.1, slow_radius: 0.25, max_heading_error: 0.4}
    fatigue: {rise_time: 0.3, fatigue_time: 20.0, fall_time: 2.0, block_time: 3.0}
  align_box:
    type: align_heading
    params: {site: box, turn_gain: 2.0, max_turn: 1.0, full_error: 0.3}
  approach_box:
    type: approach_site
    params: {site: box, speed: 0.1, slow_radius: 0.25, max_heading_error: 0.4}
    fatigue: {rise_time: 0.3, fatigue_time: 20.0, fall_time: 2.0, block_time: 3.0}
  align_dispatch:
    type: align_heading
    params: {site: dispatch, turn_gain: 2.0, max_turn: 1.0, full_error: 0.3}
  approach_dispatch:
    type: approach_site
    params: {site: dispatch, speed: 0.1, slow_radius: 0.25, max_heading_error: 0.4}
    fatigue: {rise_time: 0.3, fatigue_time: 20.0, fall_time: 2.0, block_time: 3.0}
  back_out:
    type: back_out
    params: {speed: 0.2}
  hold: {type: stop}
  grip_close:
    type: set_gripper
    params: {value: 1.0, motivation: 0.5}
  grip_open:
    type: set_gripper
    params: {value: 0.0, motivation: 0.5}
  go_stock:
    type: seek_goal
    params: {target: stock, speed: 0.38, turn_gain: 2.0, max_turn: 1.5, slow_radius: 0.6,
      tolerance: 0.05}
    fatigue: {rise_time: 0.5, fatigue_time: 40.0, fall_time: 3.0, block_time: 6.0}
  align_stock:
    type: align_heading
    params: {site: stock, turn_gain: 2.0, max_turn: 1.0, full_error: 0.3}
  approach_stock:
    type: approach_site
    params: {site: stock, speed: 0.1, slow_radius: 0.25, max_heading_error: 0.4}
    fatigue: {rise_time: 0.3, fatigue_time: 20.0, fall_time: 2.0, block_time: 3.0}
submissions:
  go_to_dock:
    behaviours: [go_dock, avoid, landmarks, wander, grip_open]
    composition: composition_table
    table: &id001
    - [1.0, 0.6, 0.5, 0.0, 1.0]
    - [1.0, 1.0, 1.0, 1.0, 1.0]
    - [0.6, 0.3, 1.0, 0.5, 1.0]
    - [0.0, 0.5, 0.0, 1.0, 1.0]
    - [1.0, 1.0, 1.0, 1.0, 1.0]
    accomplishment:
      function: approach
      params: {input: dock_distance, distance: 6.0}
  wait_for_dock:
    behaviours: [hold, avoid, grip_open]
    accomplishment:
      function: constant
      params: {level: 0.0}
  adjust_freight:
    behaviours: [align_dock, grip_open]
    accomplishment:
      function: below
      params: {input: dock_heading_abs_error, threshold: 0.1}
  load_freight:
    behaviours: [align_dock, approach_dock, grip_close]
    accomplishment:
      function: percept
      params: {input: loaded}
  exit_dock:
    behaviours: [back_out, grip_close]
    accomplishment:
      function: elapsed
      params: {duration: 2.0}
  go_to_box:
    behaviours: [go_box, avoid, landmarks, wander, grip_close]
    composition: composition_table
    table: *id001
    accomplishment:
      function: approach
      params: {input: box_distance, distance: 8.0}
  wait_for_box:
    behaviours: [hold, avoid, grip_close]
    accomplishment:
      function: constant
      params: {level: 0.0}
  download_freight:
    behaviours: [align_box, approach_box, grip_open]
    accomplishment:
      function: percept
      params: {input: unloaded}
  exit_box:
    behaviours: [back_out, grip_open]
    accomplishment:
      function: elapsed
      params: {duration: 2.0}
  go_to_charger:
    behaviours: [go_charger, avoid, landmarks, wander, grip_close]
    composition: composition_table
    table: *id001
    accomplishment:
      function: approach
      params: {input: charger_distance, distance: 8.0}
  charge:
    behaviours: [hold, grip_close]
    accomplishment:
      function: percept
      params: {input: battery}
  go_to_dispatch:
    behaviours: [go_dispatch, avoid, landmarks, wander, grip_close]
    composition: composition_table
    table: *id001
    accomplishment:
      function: approach
      params: {input: dispatch_distance, distance: 8.0}
  hand_over:
    behaviours: [align_dispatch, approach_dispatch, grip_open]
    accomplishment:
      function: percept
      params: {input: unloaded}
  exit_dispatch:
    behaviours: [back_out, grip_open]
    accomplishment:
      function: elapsed
      params: {duration: 2.0}
  go_to_parking:
    behaviours: [go_parking, avoid, landmarks, wander, grip_close]
    composition: composition_table
    table: *id001
    accomplishment:
      function: approach
      params: {input: parking_distance, distance: 8.0}
  wait:
    behaviours: [hold, grip_close]
    accomplishment:
      function: constant
      params: {level: 1.0}
  go_to_stock:
    behaviours: [go_stock, avoid, landmarks, wander, grip_open]
    composition: composition_table
    table:
    - [1.0, 0.6, 0.5, 0.0, 1.0]
    - [1.0, 1.0, 1.0, 1.0, 1.0]
    - [0.6, 0.3, 1.0, 0.5, 1.0]
    - [0.0, 0.5, 0.0, 1.0, 1.0]
    - [1.0, 1.0, 1.0, 1.0, 1.0]
    accomplishment:
      function: approach
      params: {input: stock_distance, distance: 8.0}
  wait_for_stock:
    behaviours: [hold, avoid, grip_open]
    accomplishment:
      function: constant
      params: {level: 0.0}
  adjust_stock:
    behaviours: [align_stock, grip_open]
    accomplishment:
      function: below
      params: {input: stock_heading_abs_error, threshold: 0.1}
  pick_from_box:
    behaviours: [align_stock, approach_stock, grip_close]
    accomplishment:
      function: percept
      params: {input: loaded}
  exit_stock:
    behaviours: [back_out, grip_close]
    accomplishment:
      function: elapsed
      params: {duration: 2.0}
missions:
  freight_reception:
    initial: go_to_dock
    states: {go_to_dock: go_to_dock, wait_for_dock: wait_for_dock, adjust_freight: adjust_freight,
      load_freight: load_freight, exit_dock: exit_dock, go_to_box: go_to_box, wait_for_box: wait_for_box,
      download_freight: download_freight, exit_box: exit_box, cross_dock: go_to_dispatch,
      cross_dock_hand_over: hand_over, cross_dock_exit: exit_dispatch}
    transitions:
    - from: go_to_dock
      to: go_to_box
      condition: above
      params: {input: loaded, threshold: 0.5}
    - from: go_to_dock
      to: wait_for_dock
      condition: is_true
      params: {input: dock_blocked}
    - from: go_to_dock
      to: adjust_freight
      condition: below
      params: {input: dock_distance, threshold: 0.12}
    - from: go_to_dock
      to: adjust_freight
      condition: below
      params: {input: dock_goal_distance, threshold: 0.4}
    - from: wait_for_dock
      to: go_to_dock
      condition: is_false
      params: {input: dock_busy}
    - from: adjust_freight
      to: load_freight
      condition: below
      params: {input: dock_heading_abs_error, threshold: 0.1}
    - from: adjust_freight
      to: go_to_dock
      condition: after
      params: {duration: 10.0}
    - from: load_freight
      to: exit_dock
      condition: above
      params: {input: loaded, threshold: 0.5}
    - from: load_freight
      to: exit_dock
      condition: after
      params: {duration: 25.0}
    - from: exit_dock
      to: go_to_box
      condition: after
      params: {duration: 2.0}
    - from: go_to_box
      to: go_to_dock
      condition: below
      params: {input: loaded, threshold: 0.5}
    - from: go_to_box
      to: wait_for_box
      condition: all_of
      params:
        conditions:
        - condition: is_true
          params: {input: box_full}
        - condition: below
          params: {input: box_distance, threshold: 1.5}
    - from: wait_for_box
      to: go_to_box
      condition: is_false
      params: {input: box_full}
    - from: wait_for_box
      to: cross_dock
      condition: after
      params: {duration: 15.0}
    - from: cross_dock
      to: go_to_dock
      condition: below
      params: {input: loaded, threshold: 0.5}
    - from: cross_dock
      to: cross_dock_hand_over
      condition: below
      params: {input: dispatch_distance, threshold: 0.12}
    - from: cross_dock
      to: cross_dock_hand_over
      condition: below
      params: {input: dispatch_goal_distance, threshold: 0.4}
    - from: cross_dock_hand_over
      to: cross_dock_exit
      condition: below
      params: {input: loaded, threshold: 0.5}
    - from: cross_dock_hand_over
      to: cross_dock_exit
      condition: after
      params: {duration: 25.0}
    - from: cross_dock_exit
      to: go_to_dock
      condition: after
      params: {duration: 2.0}
    - from: go_to_box
      to: download_freight
      condition: below
      params: {input: box_distance, threshold: 0.12}
    - from: go_to_box
      to: download_freight
      condition: below
      params: {input: box_goal_distance, threshold: 0.4}
    - from: download_freight
      to: exit_box
      condition: below
      params: {input: loaded, threshold: 0.5}
    - from: download_freight
      to: exit_box
      condition: after
      params: {duration: 25.0}
    - from: exit_box
      to: go_to_dock
      condition: after
      params: {duration: 2.0}
  battery_charging:
    initial: go_to_charger
    states: {go_to_charger: go_to_charger, charge: charge}
    transitions:
    - from: go_to_charger
      to: charge
      condition: is_true
      params: {input: on_charger}
    - from: charge
      to: go_to_charger
      condition: is_false
      params: {input: on_charger}
    final: [charge]
  standby:
    initial: go_to_parking
    states: {go_to_parking: go_to_parking, wait: wait}
    transitions:
    - from: go_to_parking
      to: wait
      condition: below
      params: {input: parking_distance, threshold: 0.4}
    - from: wait
      to: go_to_parking
      condition: above
      params: {input: parking_distance, threshold: 1.2}
    final: [wait]
  dispatching_objects:
    initial: go_to_stock
    states: {go_to_stock: go_to_stock, wait_for_stock: wait_for_stock, adjust_stock: adjust_stock,
      pick_from_box: pick_from_box, exit_stock: exit_stock, go_to_dispatch: go_to_dispatch,
      hand_over: hand_over, exit_dispatch: exit_dispatch}
    transitions:
    - from: go_to_stock
      to: go_to_dispatch
      condition: above
      params: {input: loaded, threshold: 0.5}
    - from: go_to_stock
      to: wait_for_stock
      condition: is_false
      params: {input: stock_available}
    - from: go_to_stock
      to: adjust_stock
      condition: below
      params: {input: stock_distance, threshold: 0.12}
    - from: go_to_stock
      to: adjust_stock
      condition: below
      params: {input: stock_goal_distance, threshold: 0.4}
    - from: wait_for_stock
      to: go_to_stock
      condition: is_true
      params: {input: stock_available}
    - from: adjust_stock
      to: pick_from_box
      condition: below
      params: {input: stock_heading_abs_error, threshold: 0.1}
    - from: adjust_stock
      to: go_to_stock
      condition: after
      params: {duration: 10.0}
    - from: pick_from_box
      to: exit_stock
      condition: above
      params: {input: loaded, threshold: 0.5}
    - from: pick_from_box
      to: exit_stock
      condition: after
      params: {duration: 25.0}
    - from: exit_stock
      to: go_to_dispatch
      condition: after
      params: {duration: 2.0}
    - from: go_to_dispatch
      to: go_to_stock
      condition: below
      params: {input: loaded, threshold: 0.5}
    - from: go_to_dispatch
      to: hand_over
      condition: below
      params: {input: dispatch_distance, threshold: 0.12}
    - from: go_to_dispatch
      to: hand_over
      condition: below
      params: {input: dispatch_goal_distance, threshold: 0.4}
    - from: hand_over
      to: exit_dispatch
      condition: below
      params: {input: loaded, threshold: 0.5}
    - from: hand_over
      to: exit_dispatch
      condition: after
      params: {duration: 25.0}
    - from: exit_dispatch
      to: go_to_stock
      condition: after
      params: {duration: 2.0}
