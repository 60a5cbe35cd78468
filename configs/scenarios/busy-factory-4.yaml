# busy-factory-4: factory-4 (the paper's factory, ROBOT2013 section 5) with heavier arrivals,
# heavy 0.08/s and normal 0.04/s instead of 0.05/s and 0.02/s; everything else is factory-4's.
# These are the rates of docs/results/generalisation-busy-factory-4 (there given with --set).
# Our choice, for the learning study: factory-4 is demand-capped (the hand-crafted controller
# serves nearly all it is offered), so a learned piece has little to win there; here it has.
#
# Offered: the phase chain (heavy 240 s -> normal 360 s -> heavy or none 180 s, 1:2:1 visits)
# spends 60/285 of the time in heavy and 180/285 in normal, so 0.0421 freight/s = 151.6/h in
# expectation (factory-4: 83.4/h), plus the initial queue.
# Served, measured (the default baseline, 10 episodes x 30 min, batch seed 1000, means per hour;
# docs/results/learned-study/busy-factory-4-baseline/results.csv):
#   admitted to the dock queue 119.4 (the rest of the ~152 offered is turned away by the full
#   dock, capacity 8), picked 109.2, freight served (first deliveries + cross-docks) 107.2,
#   dispatches 41.8, throughput (first deliveries + dispatches, the study's headline) 142.4.
#   About 44 freight/h offered is never served: the headroom a learned piece can win.
#   hhamr eval --scenario busy-factory-4 --controllers baseline --seeds 10 --minutes 30 \
#       --seed 1000 --out docs/results/learned-study/busy-factory-4-baseline
# Units: metres, seconds, degrees (fields ending in _deg), battery units.
name: busy-factory-4
description: >-
  factory-4 with freight arriving 60-100 % faster (heavy 0.08/s, normal 0.04/s): about 152
  freight offered per hour, more than the hand-crafted controller serves (a scenario with
  headroom for learned pieces).
version: 1

control:
  dt: 0.1            # 10 Hz control
  max_cycles: 3000   # 5 simulated minutes

hall:
  size: [10.0, 8.0]

obstacles:
  - {kind: rect, name: shelf_north, center: [3.5, 6.2], size: [2.0, 0.6]}
  - {kind: rect, name: shelf_south, center: [3.5, 1.8], size: [2.0, 0.6]}
  - {kind: rect, name: shelf_middle, center: [6.5, 4.0], size: [0.6, 2.4]}
  - {kind: circle, name: pillar_south, center: [8.0, 2.75], radius: 0.2}
  - {kind: circle, name: pillar_north, center: [8.0, 5.25], radius: 0.2}

docks:
  - name: loading_dock
    body: {center: [0.3, 4.0], size: [0.6, 1.2]}
    pick_point: [0.65, 4.0]   # gripper (robot front) here, facing the dock (west)
    facing_deg: 180.0
    capacity: 8

boxes:   # each stores up to 16 freight; robots may take freight out again (pickable)
  - {name: box_A, body: {center: [9.7, 1.5], size: [0.6, 1.0]}, drop_point: [9.35, 1.5], facing_deg: 0.0, accepts: [A], capacity: 16, pickable: true}
  - {name: box_B, body: {center: [9.7, 4.0], size: [0.6, 1.0]}, drop_point: [9.35, 4.0], facing_deg: 0.0, accepts: [B], capacity: 16, pickable: true}
  - {name: box_C, body: {center: [9.7, 6.5], size: [0.6, 1.0]}, drop_point: [9.35, 6.5], facing_deg: 0.0, accepts: [C], capacity: 16, pickable: true}

dispatch:   # outbound dock on the top wall: freight handed over here leaves the warehouse
  - name: dispatch
    body: {center: [5.0, 7.85], size: [1.2, 0.3]}
    drop_point: [5.0, 7.55]   # gripper here, facing the wall (north)
    facing_deg: 90.0

chargers:
  - {name: charger, center: [5.0, 0.5], radius: 0.3}

landmarks:
  - {id: 0, position: [2.5, 0.05]}
  - {id: 1, position: [7.5, 0.05]}
  - {id: 2, position: [2.5, 7.95]}
  - {id: 3, position: [7.5, 7.95]}
  - {id: 4, position: [0.05, 1.5]}
  - {id: 5, position: [0.05, 6.5]}
  - {id: 6, position: [9.95, 2.75]}
  - {id: 7, position: [9.95, 5.25]}
  - {id: 8, position: [6.5, 5.21]}
  - {id: 9, position: [6.5, 2.79]}

freight:
  types: [A, B, C]
  arrival:
    phases:
      heavy:  {rate: 0.08, mean_duration: 240.0}   # merchandise reception (factory-4: 0.05)
      normal: {rate: 0.04, mean_duration: 360.0}   # standard movement (factory-4: 0.02)
      none:   {rate: 0.0,  mean_duration: 180.0}   # merchandise dispatch
    transitions:
      heavy: {normal: 1.0}
      normal: {heavy: 0.5, none: 0.5}
      none: {normal: 1.0}
    initial_phase: stationary
    initial_queue: 1

robots:
  count: 4
  types: [kertrolbot]
  spawn:
    region: [[1.5, 2.6], [5.8, 5.4]]

battery:
  capacity: 100.0
  drain_per_second: 0.03
  drain_per_metre: 0.1
  drain_carrying_per_second: 0.01
  charge_rate: 0.5
  initial: [0.6, 1.0]

gripper:
  position_tolerance: 0.1
  heading_tolerance_deg: 20.0

sensors:
  landmarks: {range: 4.0, fov_deg: 180.0, range_noise_std: 0.02, range_noise_per_metre: 0.01,
              bearing_noise_std_deg: 2.0, slots: 4, occlusion: true}
  odometry: {trans_noise: 0.05, rot_noise: 0.05, rot_per_metre_noise: 0.02}
  true_pose: false

rewards:
  delivery: 1.0
  dispatch: 1.0
  pickup: 0.0
  misdelivery: -1.0
  collision: -0.1
  battery_out: -5.0
  step: 0.0
