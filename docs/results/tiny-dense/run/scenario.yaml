# scenario 'tiny-dense', saved from /work/main/configs/scenarios/tiny-dense.yaml
name: tiny-dense
description: 'Tiny hall for learning from scratch: one robot, freight always waiting,
  60 s episodes, pick-up and approach shaping rewards.'
version: 1
control: {dt: 0.1, max_cycles: 600, substeps: null, iterations: 3, contact_margin: 0.002}
hall:
  size: [5.0, 4.0]
  walls: []
obstacles:
- kind: rect
  name: crate
  center: [3.5, 3.3]
  size: [0.6, 0.4]
docks:
- name: dock
  body:
    kind: rect
    name: null
    center: [0.25, 2.0]
    size: [0.5, 0.8]
  pick_point: [0.55, 2.0]
  facing_deg: 180.0
  capacity: 4
  freight_types: null
  freight_weights: null
  rate_scale: 1.0
boxes:
- name: box_A
  body:
    kind: rect
    name: null
    center: [4.75, 1.0]
    size: [0.5, 0.8]
  drop_point: [4.45, 1.0]
  facing_deg: 0.0
  accepts: [A]
  capacity: 16
  pickable: false
  initial_stock: 0
- name: box_B
  body:
    kind: rect
    name: null
    center: [4.75, 3.0]
    size: [0.5, 0.8]
  drop_point: [4.45, 3.0]
  facing_deg: 0.0
  accepts: [B]
  capacity: 16
  pickable: false
  initial_stock: 0
dispatch:
- name: dispatch
  body:
    kind: rect
    name: null
    center: [1.5, 0.15]
    size: [0.8, 0.3]
  drop_point: [1.5, 0.45]
  facing_deg: -90.0
chargers:
- name: charger
  center: [2.5, 0.4]
  radius: 0.3
landmarks:
- id: 0
  position: [0.05, 0.5]
- id: 1
  position: [0.05, 3.5]
- id: 2
  position: [4.95, 2.0]
- id: 3
  position: [2.5, 3.95]
freight:
  types: [A, B]
  arrival:
    phases:
      heavy: {rate: 1.0, mean_duration: 20.0}
      normal: {rate: 1.0, mean_duration: 30.0}
      none: {rate: 1.0, mean_duration: 10.0}
    transitions:
      heavy: {normal: 1.0}
      normal: {heavy: 0.5, none: 0.5}
      none: {normal: 1.0}
    initial_phase: normal
    initial_queue: 4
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
  count: 1
  types: [kertrolbot]
  starts: []
  spawn:
    region:
    - [0.9, 1.4]
    - [1.8, 2.6]
    heading_deg: null
battery:
  capacity: 100.0
  drain_per_second: 0.03
  drain_per_metre: 0.1
  drain_carrying_per_second: 0.01
  charge_rate: 0.5
  initial: [0.8, 1.0]
gripper: {position_tolerance: 0.1, heading_tolerance_deg: 20.0}
sensors:
  landmarks: {range: 4.0, fov_deg: 180.0, range_noise_std: 0.02, range_noise_per_metre: 0.01,
    bearing_noise_std_deg: 2.0, slots: 4, occlusion: true}
  odometry: {trans_noise: 0.05, rot_noise: 0.05, rot_per_metre_noise: 0.02, trans_noise_floor: 0.0,
    rot_noise_floor: 0.0}
  true_pose: false
  start_pose: {position_std: 0.05, heading_std_deg: 3.0}
rewards: {delivery: 1.0, dispatch: 1.0, pickup: 0.5, misdelivery: -1.0, collision: -0.1,
  battery_out: -5.0, step: 0.0, approach: 0.25}
map: static
events: []
physics: 2d
