# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 1
kind: motivation
algo: PPO
policy: MlpPolicy
name: motivation-factory-4-s0
command: hhamr train motivation --config configs/train/motivation-factory-4.yaml --seed
  0 --timesteps 3000000 --no-progress --out runs
seed: 0
timesteps: 3006464
wall_seconds: 523.24
scenario: factory-4
n_envs: 8
slots: 32
env_kwargs:
  mode: residual
  normalized_actions: true
normalize: true
last_eval:
  timesteps: 3000000
  mean_reward: 10.399999999999999
  best_timesteps: 3000000
  best_mean_reward: 10.399999999999999
  evaluations: 6
versions:
  python: 3.11.7
  hhamr: 0.1.0
  numpy: 2.4.6
  torch: 2.13.0+cpu
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  gymnasium: 1.4.0
git_commit: e5661ab2b0ada112b8c488e355a1f91fd5092657
history:
- command: hhamr train motivation --config configs/train/motivation-factory-4.yaml
    --seed 0 --timesteps 3000000 --no-progress --out runs
  seed: 0
  timesteps: 3000000
  wall_seconds: 523.24
  finished: '2026-12-13T21:14:54+00:00'
