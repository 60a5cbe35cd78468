# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 1
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
name: tactic-factory-4-s1
command: hhamr train tactic --config configs/train/tactic-factory-4.yaml --seed 1
  --no-progress
seed: 1
timesteps: 100352
wall_seconds: 1387.31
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
  mean_reward: 9.35
  best_timesteps: 10000
  best_mean_reward: 9.35
  evaluations: 10
imitation:
  steps: 16000
  epochs: 10
  accuracy: 1.0
  nll: 0.0048
  wall_seconds: 125.37
versions:
  python: 3.11.7
  hhamr: 0.1.0
  numpy: 2.4.6
  torch: 2.13.0+cpu
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  gymnasium: 1.4.0
git_commit: c91348fe475db5fd137ec161fe2bf9f4a5fca569
history:
- command: hhamr train tactic --config configs/train/tactic-factory-4.yaml --seed
    1 --no-progress
  seed: 1
  timesteps: 100000
  wall_seconds: 1387.31
  finished: '2026-12-13T22:39:11+00:00'
reference_eval:
  what: the hand-crafted coordinator's assignment at the decision times
  mean_reward: 9.35
  std_reward: 2.8861
  n_episodes: 4
  mean_length: 60.0
