# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 1
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
name: tactic-factory-4-s0
command: hhamr train tactic --config configs/train/tactic-factory-4.yaml --seed 0
  --timesteps 40000 --no-progress --out runs
seed: 0
timesteps: 40448
wall_seconds: 558.65
scenario: factory-4
n_envs: 8
slots: 8
env_kwargs:
  decision: period
  decision_period_s: 5.0
normalize: true
last_eval:
  timesteps: 40000
  mean_reward: 8.49375
  best_timesteps: 30000
  best_mean_reward: 8.65625
  evaluations: 4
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
- command: hhamr train tactic --config configs/train/tactic-factory-4.yaml --seed
    0 --timesteps 40000 --no-progress --out runs
  seed: 0
  timesteps: 40000
  wall_seconds: 558.65
  finished: '2026-12-13T21:15:30+00:00'
