# Example controller: a robot patrols between two sites, a and b, with a wall in the way.
# Used by the hhamr_arch tests and by `python -m hhamr_arch.demo` (run_demo).
name: patrol
description: >
  Two submissions (go to a, go to b) of three basic behaviours each (displacement to site,
  collision avoidance, wandering), fused with a composition table, run in a loop by the
  mission "patrol". The displacement behaviour fatigues when it does not reach its site,
  which gets the robot around the wall (paper, Figure 4).
imports: [hhamr_arch.basic_behaviours]
variables: {v: 0.0, w: 0.0}
initial_mission: patrol

behaviours:
  seek_a:
    type: seek_goal
    params: {target: a, speed: 0.5}
    fatigue: {rise_time: 0.5, fatigue_time: 8.0, fall_time: 2.0, block_time: 8.0}
  seek_b:
    type: seek_goal
    params: {target: b, speed: 0.5}
    fatigue: {rise_time: 0.5, fatigue_time: 8.0, fall_time: 2.0, block_time: 8.0}
  avoid:
    type: avoid_obstacle
    params: {safe_distance: 0.8, stop_distance: 0.25}
  wander:
    type: wander
    params: {motivation: 0.3, speed: 0.35, turn_std: 0.8, hold_time: 2.0}

submissions:
  go_to_a:
    behaviours: [seek_a, avoid, wander]
    composition: composition_table
    # table[i][j]: composition index of behaviour j with behaviour i. While seeking is the
    # most motivated behaviour, wandering is disjoint with it (column seek_a: wander 0).
    table:
      - [1.0, 1.0, 0.5]
      - [1.0, 1.0, 1.0]
      - [0.0, 1.0, 1.0]
    accomplishment: {function: approach, params: {input: a_distance, distance: 4.0}}
  go_to_b:
    behaviours: [seek_b, avoid, wander]
    composition: composition_table
    table:
      - [1.0, 1.0, 0.5]
      - [1.0, 1.0, 1.0]
      - [0.0, 1.0, 1.0]
    accomplishment: {function: approach, params: {input: b_distance, distance: 4.0}}

missions:
  patrol:
    initial: to_a
    states:
      to_a: {submission: go_to_a}
      to_b: {submission: go_to_b}
    transitions:
      - {from: to_a, to: to_b, condition: below, params: {input: a_distance, threshold: 0.2}}
      - {from: to_b, to: to_a, condition: below, params: {input: b_distance, threshold: 0.2}}
