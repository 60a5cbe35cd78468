# scenario 'busy-factory-4', saved from /work/main/configs/scenarios/busy-factory-4.yaml
name: busy-factory-4
description: 'factory-4 with freight arriving 60-100 % faster (heavy 0.08/s, normal
  0.04/s): about 152 freight offered per hour, more than the hand-crafted controller
  serves (a scenario with headroom for learned pieces).'
version: 1
control: {dt: 0.1, max_cycles: 3000, substeps: null, iterations: 3, contact_margin: 0.002}
hall:
  size: [10.0, 8.0]
  walls: []
obstacles:
- kind: rect
  name: shelf_north
  center: [3.5, 6.2]
  size: [2.0, 0.6]
- kind: rect
  name: shelf_south
  center: [3.5, 1.8]
  size: [2.0, 0.6]
- kind: rect
  name: shelf_middle
  center: [6.5, 4.0]
  size: [0.6, 2.4]
- kind: circle
  name: pillar_south
  center: [8.0, 2.75]
  radius: 0.2
- kind: circle
  name: pillar_north
  center: [8.0, 5.25]
  radius: 0.2
docks:
- name: loading_dock
  body:
    kind: rect
    name: null
    center: [0.3, 4.0]
    size: [0.6, 1.2]
  pick_point: [0.65, 4.0]
  facing_deg: 180.0
  capacity: 8
  freight_types: null
  freight_weights: null
  rate_scale: 1.0
boxes:
- name: box_A
  body:
    kind: rect
    name: null
    center: [9.7, 1.5]
    size: [0.6, 1.0]
  drop_point: [9.35, 1.5]
  facing_deg: 0.0
  accepts: [A]
  capacity: 16
  pickable: true
  initial_stock: 0
- name: box_B
  body:
    kind: rect
    name: null
    center: [9.7, 4.0]
    size: [0.6, 1.0]
  drop_point: [9.35, 4.0]
  facing_deg: 0.0
  accepts: [B]
  capacity: 16
  pickable: true
  initial_stock: 0
- name: box_C
  body:
    kind: rect
    name: null
    center: [9.7, 6.5]
    size: [0.6, 1.0]
  drop_point: [9.35, 6.5]
  facing_deg: 0.0
  accepts: [C]
  capacity: 16
  pickable: true
  initial_stock: 0
dispatch:
- name: dispatch
  body:
    kind: rect
    name: null
    center: [5.0, 7.85]
    size: [1.2, 0.3]
  drop_point: [5.0, 7.55]
  facing_deg: 90.0
chargers:
- name: charger
  center: [5.0, 0.5]
  radius: 0.3
landmarks:
- id: 0
  position: [2.5, 0.05]
- id: 1
  position: [7.5, 0.05]
- id: 2
  position: [2.5, 7.95]
- id: 3
  position: [7.5, 7.95]
- id: 4
  position: [0.05, 1.5]
- id: 5
  position: [0.05, 6.5]
- id: 6
  position: [9.95, 2.75]
- id: 7
  position: [9.95, 5.25]
- id: 8
  position: [6.5, 5.21]
- id: 9
  position: [6.5, 2.79]
freight:
  types: [A, B, C]
  arrival:
    phases:
      heavy: {rate: 0.08, mean_duration: 240.0}
      normal: {rate: 0.04, mean_duration: 360.0}
      none: {rate: 0.0, mean_duration: 180.0}
    transitions:
      heavy: {normal: 1.0}
      normal: {heavy: 0.5, none: 0.5}
      none: {normal: 1.0}
    initial_phase: stationary
    initial_queue: 1
robot_types:
  kertrolbot:
    radius: 0.15
    max_speed: 0.4
    max_turn_rate: 2.5
    max_accel: 1.0
    max_turn_accel: 8.0
    ir_ring: {count: 8, range: 1.0, fov_deg: 360.0, noise_std: 0.01}
    laser: null
    resources: [gripper, ir_ring, wifi]
    body: null
  yair:
    radius: 0.3
    max_speed: 0.8
    max_turn_rate: 1.8
    max_accel: 1.2
    max_turn_accel: 6.0
    ir_ring: null
    laser: {count: 32, range: 5.0, fov_deg: 270.0, noise_std: 0.02}
    resources: [gripper, laser, camera, wifi]
    body: null
robots:
  count: 4
  types: [kertrolbot]
  starts: []
  spawn:
    region:
    - [1.5, 2.6]
    - [5.8, 5.4]
    heading_deg: null
battery:
  capacity: 100.0
  drain_per_second: 0.03
  drain_per_metre: 0.1
  drain_carrying_per_second: 0.01
  charge_rate: 0.5
  initial: [0.6, 1.0]
gripper: {position_tolerance: 0.1, heading_tolerance_deg: 20.0}
sensors:
  landmarks: {range: 4.0, fov_deg: 180.0, range_noise_std: 0.02, range_noise_per_metre: 0.01,
    bearing_noise_std_deg: 2.0, slots: 4, occlusion: true}
  odometry: {trans_noise: 0.05, rot_noise: 0.05, rot_per_metre_noise: 0.02, trans_noise_floor: 0.0,
    rot_noise_floor: 0.0}
  true_pose: false
  start_pose: {position_std: 0.05, heading_std_deg: 3.0}
rewards: {delivery: 1.0, dispatch: 1.0, pickup: 0.0, misdelivery: 0.0, collision: 0.0,
  battery_out: 0.0, step: 0.0, approach: 0.0}
map: static
events: []
physics: 2d
