# baseline controller config of this run (from /work/main/configs/controllers/baseline.yaml, overrides applied)
behaviours: baseline/behaviours.yaml
coordination: baseline/coordination.yaml
localisation:
  method: ekf
  odometry_noise: {forward_std_per_m: 0.05, lateral_std_per_m: 0.02, heading_std_per_m: 0.02,
    heading_std_per_rad: 0.05}
  landmark_noise: {range_std: 0.03, range_std_per_m: 0.01, bearing_std: 0.035}
start_pose_std: [0.05, 0.05, 0.05]
planner: {resolution: 0.1, margin: 0.04, lookahead: 1.0}
staging_distance: 0.3
landmark_following: true
fatigue: true
composition: null
