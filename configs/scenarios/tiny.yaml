# tiny: a small hall for tests (2 KertrolBots, one dock, two boxes, a dispatch area on the bottom
# wall, one charger).
name: tiny
description: Small hall for fast tests; frequent arrivals and short episodes.
version: 1

control:
  dt: 0.1
  max_cycles: 200

hall:
  size: [5.0, 4.0]

obstacles:
  - {kind: circle, name: pillar, center: [2.5, 2.0], radius: 0.3}
  - {kind: rect, name: crate, center: [3.5, 3.3], size: [0.6, 0.4]}

docks:
  - name: dock
    body: {center: [0.25, 2.0], size: [0.5, 0.8]}
    pick_point: [0.55, 2.0]
    facing_deg: 180.0
    capacity: 4

boxes:
  - {name: box_A, body: {center: [4.75, 1.0], size: [0.5, 0.8]}, drop_point: [4.45, 1.0], facing_deg: 0.0, accepts: [A]}
  - {name: box_B, body: {center: [4.75, 3.0], size: [0.5, 0.8]}, drop_point: [4.45, 3.0], facing_deg: 0.0, accepts: [B]}

dispatch:
  - name: dispatch
    body: {center: [1.5, 0.15], size: [0.8, 0.3]}
    drop_point: [1.5, 0.45]   # gripper here, facing the wall (south)
    facing_deg: -90.0

chargers:
  - {name: charger, center: [2.5, 0.4], radius: 0.3}

landmarks:
  - {id: 0, position: [0.05, 0.5]}
  - {id: 1, position: [0.05, 3.5]}
  - {id: 2, position: [4.95, 2.0]}
  - {id: 3, position: [2.5, 3.95]}

freight:
  types: [A, B]
  arrival:
    phases:
      heavy:  {rate: 0.5, mean_duration: 20.0}
      normal: {rate: 0.2, mean_duration: 30.0}
      none:   {rate: 0.0, mean_duration: 10.0}
    initial_phase: normal
    initial_queue: 2

robots:
  count: 2
  types: [kertrolbot]
  spawn:
    region: [[1.0, 1.0], [2.0, 3.0]]

battery:
  capacity: 100.0
  drain_per_second: 0.03
  drain_per_metre: 0.1
  drain_carrying_per_second: 0.01
  charge_rate: 0.5
  initial: [0.8, 1.0]
