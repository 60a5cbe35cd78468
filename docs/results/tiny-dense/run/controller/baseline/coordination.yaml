# Group coordination of the baseline (paper section 4 and 5.1-5.2): the three-state plan driven
# by the freight waiting at the docks, one tactic per plan state, missions assigned by the
# battery criterion. Mission indices are positions in `missions`.
missions: [freight_reception, battery_charging, standby, relocating_objects]
robot_types: [kertrolbot, yair]
resources: [gripper, ir_ring, laser, camera, wifi]

tactics:
  # 5.2: a big amount of freight is received: 3 x Freight Reception + 1 x Battery charging,
  # not preassigned; the charging slot goes by the battery criterion and stays empty while
  # nobody needs to charge (that robot relocates stored freight, the default, so the boxes
  # do not fill up).
  merchandise_reception:
    description: Big amount of freight received; everybody unloads the dock.
    slots:
      - {mission: freight_reception, count: 3, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: battery_charging, count: 1, priority: 3}
    default: {mission: relocating_objects, requires: {resources: [gripper], min_battery: 0.15}}
  # Some freight is received: three robots on the dock, the fourth relocates stored freight to
  # the dispatch area (or charges).
  standard_movement:
    description: Some freight received; reception and relocation share the team.
    slots:
      - {mission: freight_reception, count: 3, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: battery_charging, count: 1, priority: 3}
    default: {mission: relocating_objects, requires: {resources: [gripper], min_battery: 0.15}}
  # No freight is received (merchandise dispatch): one robot keeps the dock, the others relocate
  # stored freight to the dispatch area, one charges in turn.
  merchandise_dispatch:
    description: No freight received; the team dispatches stored freight.
    slots:
      - {mission: relocating_objects, count: 2, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: freight_reception, count: 1, priority: 1, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: battery_charging, count: 1, priority: 3}
    default: {mission: standby}

plan:
  name: factory_plan
  initial: standard_movement
  states: [merchandise_reception, standard_movement, merchandise_dispatch]
  transitions:
    - {from: standard_movement, to: merchandise_reception, condition: level_above, params: {threshold: 5, min_dwell: 20.0}}
    - {from: merchandise_reception, to: standard_movement, condition: level_below, params: {threshold: 2, min_dwell: 20.0}}
    - {from: standard_movement, to: merchandise_dispatch, condition: level_below, params: {threshold: 0, min_dwell: 60.0}}
    - {from: merchandise_dispatch, to: standard_movement, condition: level_above, params: {threshold: 1, min_dwell: 20.0}}

assignment:
  assigner: battery_criterion   # or hungarian, or consensus (hhamr_arch.coordination.consensus)
  params:
    charging_mission: battery_charging
    charge_threshold: 0.45
    release_level: 0.95
    preempt_margin: 0.3
    critical_level: 0.12
    # uncertainty reserve (docs/baseline.md): battery per metre of the way to the charger, whose
    # length is bounded by the distance from the estimated position plus 3 position stds; a robot
    # whose battery less the reserve falls below critical_level is sent to charge first.
    # 0.003 = (0.1 drain/m + 0.03 drain/s / 0.38 m/s cruise) / capacity 100, x 1.5 for detours
    reserve_per_m: 0.003
    reserve_sigmas: 3.0
  scheme: replicated
  silence_timeout_s: 2.0
  decision_period_s: null

communication:
  range_m: 40.0
  loss_probability: 0.05
  latency_ticks: 1
