# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 1
kind: motivation
algo: PPO
policy: MlpPolicy
name: motivation-factory-4-s0
command: hhamr train motivation --config configs/train/motivation-factory-4.yaml --seed
  0 --no-progress
seed: 0
timesteps: 8003584
wall_seconds: 1371.56
scenario: factory-4
n_envs: 8
slots: 32
env_kwargs:
  mode: residual
  normalized_actions: true
normalize: true
last_eval:
  timesteps: 8000000
  mean_reward: 9.5
  best_timesteps: 4500000
  best_mean_reward: 10.6125
  evaluations: 16
versions:
  python: 3.11.7
  hhamr: 0.1.0
  numpy: 2.4.6
  torch: 2.13.0+cpu
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  gymnasium: 1.4.0
git_commit: ab033e533591d5b6b32f8889cef6f01efd554e66
history:
- command: hhamr train motivation --config configs/train/motivation-factory-4.yaml
    --seed 0 --no-progress
  seed: 0
  timesteps: 8000000
  wall_seconds: 1371.56
  finished: '2026-12-13T21:58:26+00:00'
reference_eval:
  what: gain 1 on every hand-crafted motivation (the baseline)
  mean_reward: 7.1875
  std_reward: 1.2908
  n_episodes: 8
  mean_length: 3000.0
