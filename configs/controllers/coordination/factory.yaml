# Group coordination of the factory of paper section 5: four gripper robots move freight from a
# loading dock to unload boxes and take turns at one charging station.
#
# Missions are indices into `missions` (the order is the mission index everywhere).
missions: [freight_reception, battery_charging, relocating_objects]
robot_types: [kertrolbot]
resources: [gripper, rangefinder]

tactics:
  # Section 5.2: a big amount of freight is received. 3 x Freight Reception + 1 x Battery
  # charging, not preassigned; the charging slot goes by the battery criterion and stays empty
  # (that robot joins freight reception, the default) while nobody needs to charge.
  merchandise_reception:
    description: Big amount of freight received; everybody unloads the dock.
    slots:
      - mission: freight_reception
        count: 3
        priority: 2
        requires: {resources: [gripper], min_battery: 0.15}
      - mission: battery_charging
        count: 1
        priority: 3
    default: {mission: freight_reception, requires: {resources: [gripper], min_battery: 0.15}}

  # Some freight is received: two robots on the dock, one relocating boxes, one charging.
  standard_movement:
    description: Some freight received; reception and box relocation share the team.
    slots:
      - mission: freight_reception
        count: 2
        priority: 2
        requires: {resources: [gripper], min_battery: 0.15}
      - mission: relocating_objects
        count: 1
        priority: 1
        requires: {resources: [gripper], min_battery: 0.15}
      - mission: battery_charging
        count: 1
        priority: 3
    default: {mission: freight_reception, requires: {resources: [gripper], min_battery: 0.15}}

  # No freight is received: relocate the stored freight towards dispatch; one robot still
  # watches the dock.
  merchandise_dispatch:
    description: No freight received; the team relocates stored freight for dispatch.
    slots:
      - mission: relocating_objects
        count: 2
        priority: 2
        requires: {resources: [gripper], min_battery: 0.15}
      - mission: freight_reception
        count: 1
        priority: 1
        requires: {resources: [gripper], min_battery: 0.15}
      - mission: battery_charging
        count: 1
        priority: 3
    default: {mission: relocating_objects, requires: {resources: [gripper], min_battery: 0.15}}

# Section 5.1: the three-state plan driven by the freight arrival level (here the number of
# freight items waiting at the dock). Hysteresis: entering a busier state needs a higher level
# than leaving it (dead bands 3..6 and 0..1), and every state is held at least 20 s.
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
  assigner: battery_criterion
  params:
    charging_mission: battery_charging
    charge_threshold: 0.5     # a robot may be sent to charge below 50 %
    release_level: 0.95       # and charges until 95 % (hysteresis)
    preempt_margin: 0.3       # a robot 30 points weaker than the charging one takes over
    critical_level: 0.1       # loaded robots deliver first unless below 10 %
  scheme: replicated          # every robot decides on what it received
  silence_timeout_s: 2.0      # a robot unheard for 2 s is considered gone
  decision_period_s: null     # decide on events only

communication:
  range_m: 40.0
  loss_probability: 0.05
  latency_ticks: 1
