# tiny-dense: the tiny hall made for learning from scratch (our choice, not the paper's): one
# KertrolBot, freight always waiting at the dock, 60-second episodes (so a short PPO run sees
# hundreds of episode ends) and dense shaping: a pick-up reward and an approach reward per metre
# of progress toward the robot's current target (hhamr_env/warehouse/shaping.py). Without the
# shaping a policy acting at random almost never closes its gripper at the pick point, facing
# the dock, and never sees a delivery reward.
#
#   hhamr train end-to-end --config configs/train/tiny-dense-end-to-end.yaml
name: tiny-dense
description: >-
  Tiny hall for learning from scratch: one robot, freight always waiting, 60 s episodes, pick-up
  and approach shaping rewards.
version: 1

control:
  dt: 0.1
  max_cycles: 600    # 60 simulated seconds

hall:
  size: [5.0, 4.0]

obstacles:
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
    drop_point: [1.5, 0.45]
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
      heavy:  {rate: 1.0, mean_duration: 20.0}
      normal: {rate: 1.0, mean_duration: 30.0}
      none:   {rate: 1.0, mean_duration: 10.0}
    initial_phase: normal
    initial_queue: 4

robots:
  count: 1
  types: [kertrolbot]
  spawn:
    region: [[0.9, 1.4], [1.8, 2.6]]

battery:
  capacity: 100.0
  drain_per_second: 0.03
  drain_per_metre: 0.1
  drain_carrying_per_second: 0.01
  charge_rate: 0.5
  initial: [0.8, 1.0]

rewards:
  delivery: 1.0
  dispatch: 1.0
  pickup: 0.5
  approach: 0.25     # per metre of progress: about 1.0 for a dock-to-box trip of 4 m
  misdelivery: -1.0
  collision: -0.1
