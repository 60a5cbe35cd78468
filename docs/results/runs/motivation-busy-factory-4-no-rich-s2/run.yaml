# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: motivation
algo: PPO
policy: MlpPolicy
name: motivation-busy-factory-4-no-rich-s2
command: hhamr train motivation --config configs/train/motivation-busy-factory-4-no-rich.yaml
  --seed 2 --out /work/runs-new --no-progress
seed: 2
timesteps: 100352
wall_seconds: 263.84
scenario: busy-factory-4
n_envs: 8
slots: 32
env_kwargs:
  mode: residual
  decision_period_s: 1.0
  additive: true
  normalized_actions: true
normalize: true
last_eval:
  timesteps: 100000
  mean_reward: 13.5
  best_timesteps: 100000
  best_mean_reward: 13.5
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
- command: hhamr train motivation --config configs/train/motivation-busy-factory-4-no-rich.yaml
    --seed 2 --out /work/runs-new --no-progress
  seed: 2
  timesteps: 100000
  wall_seconds: 263.84
  finished: '2026-12-18T17:56:47+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:1273db5edeb529b4635f3a46f539f37d996321c1d80f4861dc397e03c0cede1b
  policy.yaml: sha256:40b05de410c87d48ed05bf804b6d15ee8333e13a95495656678b363acb3b38a6
  scenario.yaml: sha256:c87a46a795dd5d7ece791cfc5c63887e867062a52f86e7c48d26963d649acb4d
  train.yaml: sha256:d95eefb3644718dad6ac1cc631e4bcd42b910d318631df33f5ee15416e33792b
