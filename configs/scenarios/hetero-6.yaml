# hetero-6: a larger factory with both robot types: four KertrolBots (IR ring) and two YAIRs
# (laser). Same dock, freight types and boxes as factory-4 (pickable, with a dispatch area on the
# top wall), so the observation layout is the same and policies trained on factory-4 can be
# evaluated here.
name: hetero-6
description: >-
  Heterogeneous team in a 12 m x 9 m factory: one loading dock, three pickable boxes, a dispatch
  area, two chargers, four KertrolBots and two YAIRs.
version: 1

control:
  dt: 0.1
  max_cycles: 3000

hall:
  size: [12.0, 9.0]

obstacles:
  - {kind: rect, name: shelf_north, center: [4.0, 7.0], size: [2.4, 0.6]}
  - {kind: rect, name: shelf_south, center: [4.0, 2.0], size: [2.4, 0.6]}
  - {kind: rect, name: shelf_middle, center: [7.5, 4.5], size: [0.6, 2.6]}
  - {kind: circle, name: pillar_south, center: [9.5, 3.0], radius: 0.2}
  - {kind: circle, name: pillar_north, center: [9.5, 6.0], radius: 0.2}

docks:
  - name: loading_dock
    body: {center: [0.3, 4.5], size: [0.6, 1.4]}
    pick_point: [0.65, 4.5]
    facing_deg: 180.0
    capacity: 10

boxes:
  - {name: box_A, body: {center: [11.7, 1.5], size: [0.6, 1.2]}, drop_point: [11.35, 1.5], facing_deg: 0.0, accepts: [A], capacity: 16, pickable: true}
  - {name: box_B, body: {center: [11.7, 4.5], size: [0.6, 1.2]}, drop_point: [11.35, 4.5], facing_deg: 0.0, accepts: [B], capacity: 16, pickable: true}
  - {name: box_C, body: {center: [11.7, 7.5], size: [0.6, 1.2]}, drop_point: [11.35, 7.5], facing_deg: 0.0, accepts: [C], capacity: 16, pickable: true}

dispatch:
  - name: dispatch
    body: {center: [6.0, 8.85], size: [1.2, 0.3]}
    drop_point: [6.0, 8.55]
    facing_deg: 90.0

chargers:
  - {name: charger_west, center: [3.0, 0.5], radius: 0.4}
  - {name: charger_east, center: [7.5, 0.5], radius: 0.4}

landmarks:
  - {id: 0, position: [3.0, 0.05]}
  - {id: 1, position: [9.0, 0.05]}
  - {id: 2, position: [3.0, 8.95]}
  - {id: 3, position: [9.0, 8.95]}
  - {id: 4, position: [0.05, 1.5]}
  - {id: 5, position: [0.05, 7.5]}
  - {id: 6, position: [11.95, 3.0]}
  - {id: 7, position: [11.95, 6.0]}
  - {id: 8, position: [7.5, 5.81]}
  - {id: 9, position: [7.5, 3.19]}

freight:
  types: [A, B, C]
  arrival:
    phases:
      heavy:  {rate: 0.08, mean_duration: 240.0}
      normal: {rate: 0.03, mean_duration: 360.0}
      none:   {rate: 0.0,  mean_duration: 180.0}
    initial_phase: stationary
    initial_queue: 1

robots:
  count: 6
  types: [kertrolbot, kertrolbot, yair]
  spawn:
    region: [[1.6, 2.8], [6.8, 6.2]]

battery:
  capacity: 100.0
  drain_per_second: 0.03
  drain_per_metre: 0.1
  drain_carrying_per_second: 0.01
  charge_rate: 0.5
  initial: [0.6, 1.0]
