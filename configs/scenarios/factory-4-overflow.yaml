# factory-4-overflow: factory-4 with small unload boxes and an overflow box, for the relocation
# of paper 5.3 ("load collection in a given box to move it to another"). The three boxes of
# factory-4 hold 8 freight each and start with 6 (75 %); an overflow box on the south wall
# accepts every type and holds 24. It is listed first, so each type's own box (the last box
# listed that accepts it) stays the one freight reception delivers to; relocation moves freight
# from a box that is full or nearly full for its type into the overflow box
# (configs/controllers/baseline-overflow.yaml). Everything else is factory-4's.
# Units: metres, seconds, degrees (fields ending in _deg), battery units.
name: factory-4-overflow
description: >-
  factory-4 with small unload boxes (8 freight, 6 stored at the start) and an overflow box that
  accepts every type, for box-to-box relocation (paper 5.3).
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

boxes:   # the overflow box first (so it is no type's own box), then factory-4's, smaller
  - {name: box_overflow, body: {center: [6.8, 0.3], size: [0.8, 0.6]}, drop_point: [6.8, 0.65], facing_deg: -90.0, accepts: [A, B, C], capacity: 24, pickable: true}
  - {name: box_A, body: {center: [9.7, 1.5], size: [0.6, 1.0]}, drop_point: [9.35, 1.5], facing_deg: 0.0, accepts: [A], capacity: 8, pickable: true, initial_stock: 6}
  - {name: box_B, body: {center: [9.7, 4.0], size: [0.6, 1.0]}, drop_point: [9.35, 4.0], facing_deg: 0.0, accepts: [B], capacity: 8, pickable: true, initial_stock: 6}
  - {name: box_C, body: {center: [9.7, 6.5], size: [0.6, 1.0]}, drop_point: [9.35, 6.5], facing_deg: 0.0, accepts: [C], capacity: 8, pickable: true, initial_stock: 6}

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
      heavy:  {rate: 0.05, mean_duration: 240.0}   # merchandise reception
      normal: {rate: 0.02, mean_duration: 360.0}   # standard merchandise movement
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
