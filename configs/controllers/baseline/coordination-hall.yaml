# Group coordination of the baseline for halls of any size (the generated halls hall-gen-<N>,
# hhamr_env/warehouse/halls.py): configs/controllers/baseline/coordination.yaml with slot counts
# that grow with the team (our choice; the paper's tactics are for the four robots of its
# factory, section 5.2). A count is a whole number or a rule
#   count: {base: B, per_robot: a, per_dock: b, per_arrival: c, min: m, max: M}
# = clip(floor(B + a * robots + b * docks + c * arrivals_per_min), m, M), resolved once per
# team when the controller is built (hhamr_arch/coordination/tactics.py). At 4 robots and one
# dock every count is the factory's (3 receivers, 1 charger; 2 relocators + 1 receiver in
# dispatch), so the team differs from the factory's only once it grows.
#   receivers   3 per dock in reception and standard movement (the factory's 3 for its one
#               dock): a dock serves one robot at a time, so receivers beyond a few per dock
#               queue at it (3/4 of the team on hall-gen-16's one dock delivered 34/h against
#               the fixed slots' 51/h in docs/benchmarks.md's first run); the generated halls
#               have one dock per 16 robots, so the receivers grow with the team
#   chargers    one slot per 8 robots (the halls have one charger per 8 robots)
#   dispatch    relocators 1/2 of the team, one receiver per dock keeps every dock served
# Robots left over take the default (dispatching stored freight), as in the factory file.
missions: [freight_reception, battery_charging, standby, dispatching_objects]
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
      - {mission: freight_reception, count: {per_dock: 3, min: 3}, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: battery_charging, count: {per_robot: 0.125, min: 1}, priority: 3}
    default: {mission: dispatching_objects, requires: {resources: [gripper], min_battery: 0.15}}
  # Some freight is received: three robots on the dock, the fourth relocates stored freight to
  # the dispatch area (or charges).
  standard_movement:
    description: Some freight received; reception and relocation share the team.
    slots:
      - {mission: freight_reception, count: {per_dock: 3, min: 3}, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: battery_charging, count: {per_robot: 0.125, min: 1}, priority: 3}
    default: {mission: dispatching_objects, requires: {resources: [gripper], min_battery: 0.15}}
  # No freight is received (merchandise dispatch): one robot keeps the dock, the others relocate
  # stored freight to the dispatch area, one charges in turn.
  merchandise_dispatch:
    description: No freight received; the team dispatches stored freight.
    slots:
      - {mission: dispatching_objects, count: {per_robot: 0.5, min: 2}, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: freight_reception, count: {per_dock: 1, min: 1}, priority: 1, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: battery_charging, count: {per_robot: 0.125, min: 1}, priority: 3}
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
