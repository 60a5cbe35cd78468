# baseline controller config of this run (from /work/main/configs/controllers/baseline.yaml, overrides applied)
behaviours: baseline/behaviours.yaml
coordination: baseline/coordination-paper.yaml
localisation:
  method: ekf
  odometry_noise: {forward_std_per_m: 0.05, lateral_std_per_m: 0.02, heading_std_per_m: 0.02,
    heading_std_per_rad: 0.05}
  landmark_noise: {range_std: 0.03, range_std_per_m: 0.01, bearing_std: 0.035}
  noise_reference: {trans_per_m: 0.05, heading_per_m: 0.02, heading_per_rad: 0.05,
    range_std: 0.02, range_std_per_m: 0.01, bearing_std_deg: 2.0}
start_pose_std: [0.05, 0.05, 0.05]
planner: {resolution: 0.1, margin: 0.04, lookahead: 1.0}
staging_distance: 0.3
landmark_following: true
fatigue: {enabled: true, weights: motivation}
composition: null
roles:
  navigation: {go_to_dock: dock, go_to_box: box, go_to_charger: charger, go_to_stock: stock,
    go_to_dispatch: dispatch, go_to_parking: parking}
  relocation_mission: dispatching_objects
  relocation_submissions: [go_to_stock, wait_for_stock, adjust_stock, pick_from_box,
    exit_stock, go_to_dispatch, hand_over, exit_dispatch]
  landmark_following: [landmarks]
