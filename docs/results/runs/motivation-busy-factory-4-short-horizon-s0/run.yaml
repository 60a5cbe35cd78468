# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: motivation
algo: PPO
policy: MlpPolicy
name: motivation-busy-factory-4-short-horizon-s0
command: hhamr train motivation --config /work/main/configs/train/motivation-busy-factory-4-short-horizon.yaml
  --seed 0 --out /work/abl-runs --no-progress
seed: 0
timesteps: 100352
wall_seconds: 330.62
scenario: busy-factory-4
n_envs: 8
slots: 32
env_kwargs:
  mode: residual
  decision_period_s: 1.0
  additive: true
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
  mean_reward: 8.0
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
git_commit: 94db47fa2e1910edd5106f9e5e3c70d9b6bf4bdc
history:
- command: hhamr train motivation --config /work/main/configs/train/motivation-busy-factory-4-short-horizon.yaml
    --seed 0 --out /work/abl-runs --no-progress
  seed: 0
  timesteps: 100000
  wall_seconds: 330.62
  finished: '2026-12-18T13:57:12+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:5626b73709b32659eee9b57f9d4b741c84a334a3f70dad2aaa563cf32d102f8a
  policy.yaml: sha256:c23bd1bebc5f99b786e0fb86aaacd3eb5f807f7dddbb526380a0ca9241993320
  scenario.yaml: sha256:c87a46a795dd5d7ece791cfc5c63887e867062a52f86e7c48d26963d649acb4d
  train.yaml: sha256:d3066b51fb4786561c048276ec5fc078c3b415dbda259574e10af4095ed48dd8
