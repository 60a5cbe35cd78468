# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: motivation
algo: PPO
policy: MlpPolicy
name: motivation-busy-factory-4-no-additive-s2
command: hhamr train motivation --config configs/train/motivation-busy-factory-4-no-additive.yaml
  --seed 2 --out /work/runs-new --no-progress
seed: 2
timesteps: 100352
wall_seconds: 568.87
scenario: busy-factory-4
n_envs: 8
slots: 32
env_kwargs:
  mode: residual
  decision_period_s: 1.0
  observation: rich
  normalized_actions: true
normalize: true
last_eval:
  timesteps: 100000
  mean_reward: 12.5
  best_timesteps: 100000
  best_mean_reward: 12.5
  evaluations: 1
reference_eval:
  what: gain 1 on every hand-crafted motivation (the baseline)
  mean_reward: 12.0
  std_reward: 1.0
  n_episodes: 8
  mean_length: 300.0
versions:
  python: 3.11.7
  hhamr: 0.1.0
  numpy: 2.4.6
  torch: 2.13.0+cpu
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  gymnasium: 1.4.0
git_commit: 15c14e14cd5393ed811201ae2166500a19f24067
history:
- command: hhamr train motivation --config configs/train/motivation-busy-factory-4-no-additive.yaml
    --seed 2 --out /work/runs-new --no-progress
  seed: 2
  timesteps: 100000
  wall_seconds: 568.87
  finished: '2026-12-18T17:51:15+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:92a981ed4df21c8830037c4e66a3e95c8e8f0b43b76efaaf769f0bb5bee09f2e
  policy.yaml: sha256:95ea0a58bac6fe651e9cce61a62504fe425356f9433ee4c1bedc3109e3fa49f1
  scenario.yaml: sha256:c87a46a795dd5d7ece791cfc5c63887e867062a52f86e7c48d26963d649acb4d
  train.yaml: sha256:614ace3fac9504417ce260324b45367c7c8f6eba2590c5d3aa3aeb64e6473ce0
