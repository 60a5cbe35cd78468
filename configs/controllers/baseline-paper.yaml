# The baseline controller with the group coordination of the paper (preset "baseline-paper"):
# the plan driven by the freight arriving (an online estimate of the arrival phase), three
# distinct tactics, the reception tactic's charging slot always filled
# (baseline/coordination-paper.yaml), fatigue weighting the motivation. The ablation report
# (configs/eval/ablations.yaml, docs/results/ablations-factory-4) and the plan-agreement report
# (docs/results/coordination-factory-4) name this file, so they reproduce bit for bit whatever
# the default is. It is the same controller as the default, baseline.yaml; e.g.
#   hhamr run --controller baseline --controller-arg config=configs/controllers/baseline-paper.yaml
# Paths are relative to this file's folder. Every field is documented in
# policies/baseline/controller.py (BaselineConfig).
behaviours: baseline/behaviours.yaml
coordination: baseline/coordination-paper.yaml
localisation:
  method: ekf
  odometry_noise: {forward_std_per_m: 0.05, lateral_std_per_m: 0.02, heading_std_per_m: 0.02, heading_std_per_rad: 0.05}
  landmark_noise: {range_std: 0.03, range_std_per_m: 0.01, bearing_std: 0.035}
  # The sensor noise the two noise models above were chosen for (that of the shipped scenarios):
  # the filter scales them by the scenario's sensor noise over this one, so 3x sensor noise gives
  # 3x the filter's stds. Remove it (or set it to null) to fix the filter's noise as written.
  noise_reference: {trans_per_m: 0.05, heading_per_m: 0.02, heading_per_rad: 0.05, range_std: 0.02, range_std_per_m: 0.01, bearing_std_deg: 2.0}
start_pose_std: [0.05, 0.05, 0.05]
planner: {resolution: 0.1, margin: 0.04, lookahead: 1.0}
staging_distance: 0.3
landmark_following: true
fatigue: {enabled: true, weights: motivation}
composition: null
# Which names of the behaviours file play which part in the controller (checked at load):
# navigation: submission -> the site role it drives to (dock, box, charger, stock, dispatch,
# parking); relocation_mission: the mission that moves stored freight to a dispatch area and needs the
# stock / dispatch percepts (null: relocation_submissions alone); relocation_submissions: the states that read them in any mission; landmark_following:
# the behaviours that `landmark_following: false` silences.
roles:
  navigation: {go_to_dock: dock, go_to_box: box, go_to_charger: charger, go_to_stock: stock, go_to_dispatch: dispatch, go_to_parking: parking}
  relocation_mission: dispatching_objects
  relocation_submissions: [go_to_stock, wait_for_stock, adjust_stock, pick_from_box, exit_stock, go_to_dispatch, hand_over, exit_dispatch]
  landmark_following: [landmarks]
