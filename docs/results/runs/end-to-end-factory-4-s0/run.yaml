# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 1
kind: end-to-end
algo: PPO
policy: MlpPolicy
name: end-to-end-factory-4-s0
command: hhamr train end-to-end --config configs/train/end-to-end-factory-4.yaml --seed
  0 --no-progress
seed: 0
timesteps: 6000640
wall_seconds: 2555.57
scenario: factory-4
n_envs: 8
slots: 8
env_kwargs:
  robot: 0
normalize: true
last_eval:
  timesteps: 6000000
  mean_reward: 8.7
  best_timesteps: 500000
  best_mean_reward: 8.725
  evaluations: 12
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
- command: hhamr train end-to-end --config configs/train/end-to-end-factory-4.yaml
    --seed 0 --no-progress
  seed: 0
  timesteps: 6000000
  wall_seconds: 2555.57
  finished: '2026-12-13T22:42:06+00:00'
