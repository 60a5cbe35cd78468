# Group coordination of the baseline as the paper describes it (section 4 and 5.1-5.2): the
# three-state plan driven by the freight *arriving* (an online estimate of the arrival phase from
# the dock's queue increments, policies/baseline/arrivals.py), one tactic per plan state,
# missions assigned by the battery criterion. Mission indices are positions in `missions`.
# (The coordination of earlier versions, driven by the queue level: baseline/coordination.yaml,
# preset configs/controllers/baseline-queue.yaml.)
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
      - {mission: battery_charging, count: 1, priority: 3, fill: always}
      - {mission: freight_reception, count: 3, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
    default: {mission: freight_reception, requires: {resources: [gripper], min_battery: 0.15}}
  # Some freight is received (the paper gives no tactic; our choice): two robots on the dock,
  # one relocating stored freight, charging only when a robot needs it (threshold rule); a
  # robot left over joins the reception.
  standard_movement:
    description: Some freight received; two robots unload the dock, one relocates stored freight.
    slots:
      - {mission: battery_charging, count: 1, priority: 3}
      - {mission: freight_reception, count: 2, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: dispatching_objects, count: 1, priority: 1, requires: {resources: [gripper], min_battery: 0.15}}
    default: {mission: freight_reception, requires: {resources: [gripper], min_battery: 0.15}}
  # No freight is received (the paper gives no tactic; our choice): the team takes stored
  # freight out to the dispatch area, one robot keeps the dock for a late arrival, charging
  # when needed; robots left over dispatch too.
  merchandise_dispatch:
    description: No freight received; the team dispatches stored freight, one robot keeps the dock.
    slots:
      - {mission: battery_charging, count: 1, priority: 3}
      - {mission: dispatching_objects, count: 2, priority: 2, requires: {resources: [gripper], min_battery: 0.15}}
      - {mission: freight_reception, count: 1, priority: 1, requires: {resources: [gripper], min_battery: 0.15}}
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
  scheme: replicated
  silence_timeout_s: 2.0
  decision_period_s: null

communication:
  range_m: 40.0
  loss_probability: 0.05
  latency_ticks: 1
