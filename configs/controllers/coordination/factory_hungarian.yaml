# The factory coordination with the optimal (Hungarian) assigner instead of the battery
# criterion. Same vocabulary, tactics and plan as factory.yaml; only `assignment` differs.
missions: [freight_reception, battery_charging, relocating_objects]
robot_types: [kertrolbot]
resources: [gripper, rangefinder]

tactics:
  merchandise_reception:
    slots:
      - {mission: freight_reception, count: 3, priority: 2,
         requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: battery_charging, count: 1, priority: 3}
    default: {mission: freight_reception, requires: {resources: [gripper], min_battery: 0.15}}
  standard_movement:
    slots:
      - {mission: freight_reception, count: 2, priority: 2,
         requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: relocating_objects, count: 1, priority: 1,
         requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: battery_charging, count: 1, priority: 3}
    default: {mission: freight_reception, requires: {resources: [gripper], min_battery: 0.15}}
  merchandise_dispatch:
    slots:
      - {mission: relocating_objects, count: 2, priority: 2,
         requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: freight_reception, count: 1, priority: 1,
         requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: battery_charging, count: 1, priority: 3}
    default: {mission: relocating_objects, requires: {resources: [gripper], min_battery: 0.15}}

plan:
  name: factory_plan
  initial: standard_movement
  states: [merchandise_reception, standard_movement, merchandise_dispatch]
  transitions:
    - {from: standard_movement, to: merchandise_reception, condition: level_above,
       params: {threshold: 6, min_dwell: 20.0}}
    - {from: merchandise_reception, to: standard_movement, condition: level_below,
       params: {threshold: 3, min_dwell: 20.0}}
    - {from: standard_movement, to: merchandise_dispatch, condition: level_below,
       params: {threshold: 0, min_dwell: 20.0}}
    - {from: merchandise_dispatch, to: standard_movement, condition: level_above,
       params: {threshold: 1, min_dwell: 20.0}}

assignment:
  assigner: hungarian
  params:
    charging_mission: battery_charging
    charge_threshold: 0.5
    release_level: 0.95
    w_battery: 1.0            # weak robots charge, strong robots work
    w_distance: 0.05          # per metre to the mission's site (sites come from the scenario)
    w_switch: 0.5             # hysteresis: changing mission costs half a battery
    w_fill: 10.0              # filling a slot beats leaving it to the default mission
  scheme: replicated
  silence_timeout_s: 2.0
  decision_period_s: 10.0     # distances change continuously: re-decide every 10 s

communication:
  range_m: 40.0
  loss_probability: 0.05
  latency_ticks: 1
