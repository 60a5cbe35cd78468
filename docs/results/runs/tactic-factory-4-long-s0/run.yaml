# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 1
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
name: tactic-factory-4-long-s0
command: hhamr train tactic --config configs/train/tactic-factory-4-long.yaml --seed
  0 --no-progress
seed: 0
timesteps: 100352
wall_seconds: 1248.75
scenario: factory-4
n_envs: 8
slots: 8
env_kwargs:
  decision: period
  decision_period_s: 5.0
  hint: true
normalize: true
last_eval:
  timesteps: 100000
  mean_reward: 54.92500000000004
  best_timesteps: 40000
  best_mean_reward: 54.96250000000005
  evaluations: 10
imitation:
  steps: 16000
  epochs: 10
  accuracy: 1.0
  nll: 0.0072
  wall_seconds: 274.36
versions:
  python: 3.11.7
  hhamr: 0.1.0
  numpy: 2.4.6
  torch: 2.13.0+cpu
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  gymnasium: 1.4.0
git_commit: 0a736cfde18b2f94a6193f5c9a4018a52b72d1dc
history:
- command: hhamr train tactic --config configs/train/tactic-factory-4-long.yaml --seed
    0 --no-progress
  seed: 0
  timesteps: 100000
  wall_seconds: 1248.75
  finished: '2026-12-13T23:18:55+00:00'
reference_eval:
  what: the hand-crafted coordinator's assignment at the decision times
  mean_reward: 54.925
  std_reward: 6.775
  n_episodes: 2
  mean_length: 360.0
