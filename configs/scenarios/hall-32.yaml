# hall-32: a large distribution hall, 40 m x 30 m, with 32 robots of both types (24 KertrolBots,
# 8 YAIRs), two loading docks, four freight types and pickable boxes, a dispatch area on the top
# wall, four chargers, twelve shelves.
# Used for scaling tests and benchmarks (override n_robots up to 256).
name: hall-32
description: >-
  Large hall with two docks, four pickable boxes, a dispatch area, four chargers, 12 shelves and
  32 robots.
version: 1

control:
  dt: 0.1
  max_cycles: 3000

hall:
  size: [40.0, 30.0]

obstacles:
  - {kind: rect, name: shelf_0, center: [12.0, 6.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_1, center: [12.0, 12.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_2, center: [12.0, 18.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_3, center: [12.0, 24.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_4, center: [20.0, 6.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_5, center: [20.0, 12.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_6, center: [20.0, 18.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_7, center: [20.0, 24.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_8, center: [28.0, 6.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_9, center: [28.0, 12.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_10, center: [28.0, 18.0], size: [4.0, 0.8]}
  - {kind: rect, name: shelf_11, center: [28.0, 24.0], size: [4.0, 0.8]}
  - {kind: circle, name: pillar_0, center: [16.0, 9.0], radius: 0.3}
  - {kind: circle, name: pillar_1, center: [24.0, 9.0], radius: 0.3}
  - {kind: circle, name: pillar_2, center: [16.0, 21.0], radius: 0.3}
  - {kind: circle, name: pillar_3, center: [24.0, 21.0], radius: 0.3}
  - {kind: circle, name: pillar_4, center: [8.0, 15.0], radius: 0.3}
  - {kind: circle, name: pillar_5, center: [32.0, 15.0], radius: 0.3}

docks:
  - name: dock_0
    body: {center: [0.3, 10.0], size: [0.6, 1.6]}
    pick_point: [0.65, 10.0]
    facing_deg: 180.0
    capacity: 16
  - name: dock_1
    body: {center: [0.3, 20.0], size: [0.6, 1.6]}
    pick_point: [0.65, 20.0]
    facing_deg: 180.0
    capacity: 16

boxes:
  - {name: box_A, body: {center: [39.7, 6.0], size: [0.6, 1.6]}, drop_point: [39.35, 6.0], facing_deg: 0.0, accepts: [A], capacity: 16, pickable: true}
  - {name: box_B, body: {center: [39.7, 12.0], size: [0.6, 1.6]}, drop_point: [39.35, 12.0], facing_deg: 0.0, accepts: [B], capacity: 16, pickable: true}
  - {name: box_C, body: {center: [39.7, 18.0], size: [0.6, 1.6]}, drop_point: [39.35, 18.0], facing_deg: 0.0, accepts: [C], capacity: 16, pickable: true}
  - {name: box_D, body: {center: [39.7, 24.0], size: [0.6, 1.6]}, drop_point: [39.35, 24.0], facing_deg: 0.0, accepts: [D], capacity: 16, pickable: true}

dispatch:
  - name: dispatch
    body: {center: [20.0, 29.8], size: [1.6, 0.4]}
    drop_point: [20.0, 29.45]
    facing_deg: 90.0

chargers:
  - {name: charger_0, center: [10.0, 0.6], radius: 0.45}
  - {name: charger_1, center: [30.0, 0.6], radius: 0.45}
  - {name: charger_2, center: [10.0, 29.4], radius: 0.45}
  - {name: charger_3, center: [30.0, 29.4], radius: 0.45}

landmarks:
  - {id: 0, position: [5.0, 0.05]}
  - {id: 1, position: [15.0, 0.05]}
  - {id: 2, position: [25.0, 0.05]}
  - {id: 3, position: [35.0, 0.05]}
  - {id: 4, position: [5.0, 29.95]}
  - {id: 5, position: [15.0, 29.95]}
  - {id: 6, position: [25.0, 29.95]}
  - {id: 7, position: [35.0, 29.95]}
  - {id: 8, position: [0.05, 5.0]}
  - {id: 9, position: [0.05, 15.0]}
  - {id: 10, position: [0.05, 25.0]}
  - {id: 11, position: [39.95, 3.0]}
  - {id: 12, position: [39.95, 15.0]}
  - {id: 13, position: [39.95, 27.0]}
  - {id: 14, position: [9.99, 6.0]}
  - {id: 15, position: [9.99, 12.0]}
  - {id: 16, position: [9.99, 18.0]}
  - {id: 17, position: [9.99, 24.0]}
  - {id: 18, position: [17.99, 6.0]}
  - {id: 19, position: [17.99, 12.0]}
  - {id: 20, position: [17.99, 18.0]}
  - {id: 21, position: [17.99, 24.0]}
  - {id: 22, position: [25.99, 6.0]}
  - {id: 23, position: [25.99, 12.0]}
  - {id: 24, position: [25.99, 18.0]}
  - {id: 25, position: [25.99, 24.0]}

freight:
  types: [A, B, C, D]
  arrival:
    phases:
      heavy:  {rate: 0.2, mean_duration: 300.0}
      normal: {rate: 0.08, mean_duration: 400.0}
      none:   {rate: 0.0, mean_duration: 200.0}
    initial_phase: stationary
    initial_queue: 2

robots:
  count: 32
  types: [kertrolbot, kertrolbot, kertrolbot, yair]
  spawn:
    region: [[3.0, 2.0], [37.0, 28.0]]

battery:
  capacity: 100.0
  drain_per_second: 0.03
  drain_per_metre: 0.1
  drain_carrying_per_second: 0.01
  charge_rate: 0.5
  initial: [0.6, 1.0]

sensors:
  landmarks: {range: 6.0, fov_deg: 180.0, slots: 4}
