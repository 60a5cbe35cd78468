# baseline/coordination-paper-hall.yaml with the centralised scheme: one coordinator per env (a
# base station that sees every robot's message as sent) instead of every robot deciding on what
# it received. The bounded alternative for large teams: the replicated scheme runs the
# assignment in every robot's view, O(C R^2) with C = R / 8 always-filled charging slots; one
# view is O(C R) (docs/benchmarks.md, "Team throughput"). A different controller (no decision in
# the robots, a single point of failure), not a speed-up of the same one.
# The paper's group coordination (baseline/coordination-paper.yaml: the plan driven by the freight
# arriving, three distinct tactics, the reception charging slot always filled) for halls of any
# size (hhamr_env/warehouse/halls.py: hall-gen-<N>, longhall-gen-<N>), with slot counts that grow
# with the team and the docks (our choice; the paper's tactics are for the four robots of its
# factory, section 5.2). A count is a whole number or a rule
#   count: {base: B, per_robot: a, per_dock: b, per_arrival: c, min: m, max: M}
# = clip(floor(B + a * robots + b * docks + c * arrivals_per_min), m, M), resolved once per
# team when the controller is built (hhamr_arch/coordination/tactics.py). At 4 robots and one
# dock every count is the factory's, so the tactics differ from coordination-paper.yaml only once
# the team grows:
#   receivers   3 per dock in reception, 2 per dock in standard movement, 1 per dock in
#               dispatch (the factory's 3 / 2 / 1 for its one dock); robots left over take the
#               tactic's default mission, as in the factory file
#   chargers    one slot per 8 robots (the generated halls have one charger per 8 robots); in
#               reception every one is filled by the battery criterion, as the factory's one
#   dispatch    relocators: 1 per 4 robots in standard movement (the factory's 1), 1 per 2 in
#               dispatch (its 2)
# Communication covers the whole hall (range_m: null: a building's wireless network, our choice):
# with the factory's 40 m a robot of a long hall would assign the always-filled charging slots
# among the robots it hears, and every group of robots out of each other's range would send its
# own weakest to charge.
missions: [freight_reception, battery_charging, standby, dispatching_objects]
robot_types: [kertrolbot, yair]
resources: [gripper, ir_ring, laser, camera, wifi]

tactics:
  # 5.2: a big amount of freight is received: 3 x Freight Reception + 1 x Battery charging, not
  # preassigned; the charging slot is always filled (`fill: always`) by the robot the battery
  # criterion picks, the weakest one free to charge (a loaded robot delivers first).
  merchandise_reception:
    description: Big amount of freight received; three robots unload the dock, one recharges.
    slots:
      - {mission: battery_charging, count: {per_robot: 0.125, min: 1}, priority: 3, fill: always}
      - {mission: freight_reception, count: {per_dock: 3, min: 3}, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
    default: {mission: freight_reception, requires: {resources: [gripper], min_battery: 0.15}}
  # Some freight is received (the paper gives no tactic; our choice): two robots on the dock,
  # one relocating stored freight, charging only when a robot needs it (threshold rule); a
  # robot left over joins the reception.
  standard_movement:
    description: Some freight received; two robots unload the dock, one relocates stored freight.
    slots:
      - {mission: battery_charging, count: {per_robot: 0.125, min: 1}, priority: 3}
      - {mission: freight_reception, count: {per_dock: 2, min: 2}, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: dispatching_objects, count: {per_robot: 0.25, min: 1}, priority: 1, requires: {resources: [gripper], min_battery: 0.15}}
    default: {mission: freight_reception, requires: {resources: [gripper], min_battery: 0.15}}
  # No freight is received (the paper gives no tactic; our choice): the team takes stored
  # freight out to the dispatch area, one robot keeps the dock for a late arrival, charging
  # when needed; robots left over dispatch too.
  merchandise_dispatch:
    description: No freight received; the team dispatches stored freight, one robot keeps the dock.
    slots:
      - {mission: battery_charging, count: {per_robot: 0.125, min: 1}, priority: 3}
      - {mission: dispatching_objects, count: {per_robot: 0.5, min: 2}, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: freight_reception, count: {per_dock: 1, min: 1}, priority: 1, requires: {resources: [gripper], min_battery: 0.15}}
    default: {mission: dispatching_objects, requires: {resources: [gripper], min_battery: 0.15}}

# Paper 5.1: reception = "a big amount of freight is receipt" (phase heavy), standard movement =
# "some freight" (normal), dispatch = "no freight" (none). The plan reads the filter's belief
# p_heavy / p_normal / p_none (phase_estimate below). Hysteresis (our choice): a state is
# entered when its phase's belief reaches 0.6 and left when it falls to 0.3, and held at least
# 10 s; the transitions follow the arrival chain (heavy <-> normal <-> none). The thresholds
# were chosen on simulated factory-4 arrivals to keep the agreement with the true phase close to
# the argmax filter's while switching about as often as the phase changes; the measured
# agreement and switch counts are in docs/results/coordination-factory-4/.
plan:
  name: factory_plan
  initial: standard_movement
  states: [merchandise_reception, standard_movement, merchandise_dispatch]
  transitions:
    - {from: standard_movement, to: merchandise_reception, condition: level_above, params: {input: p_heavy, threshold: 0.6, min_dwell: 10.0}}
    - {from: standard_movement, to: merchandise_dispatch, condition: level_above, params: {input: p_none, threshold: 0.6, min_dwell: 10.0}}
    - {from: merchandise_reception, to: standard_movement, condition: level_below, params: {input: p_heavy, threshold: 0.3, min_dwell: 10.0}}
    - {from: merchandise_dispatch, to: standard_movement, condition: level_below, params: {input: p_none, threshold: 0.3, min_dwell: 10.0}}

# The arrival-phase filter (hhamr_arch/coordination/arrivals.py), its parameters from the scenario.
phase_estimate: {parameters: scenario}

assignment:
  assigner: battery_criterion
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
  scheme: centralised
  silence_timeout_s: 2.0
  decision_period_s: null

communication:
  range_m: null
  loss_probability: 0.05
  latency_ticks: 1
