# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: motivation
algo: PPO
policy: MlpPolicy
name: motivation-busy-factory-4-s3
command: hhamr train motivation --config configs/train/motivation-busy-factory-4.yaml
  --seed 3 --out /tmp/h11c/study
seed: 3
timesteps: 100352
wall_seconds: 1133.17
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
  mean_reward: 8.5
  best_timesteps: 100000
  best_mean_reward: 8.5
  evaluations: 1
reference_eval:
  what: gain 1 on every hand-crafted motivation (the baseline)
  mean_reward: 7.5
  std_reward: 0.5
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
git_commit: 55efcd9174ae0202029df6ea1b747857f97b206b
history:
- command: hhamr train motivation --config configs/train/motivation-busy-factory-4.yaml
    --seed 3 --out /tmp/h11c/study
  seed: 3
  timesteps: 100000
  wall_seconds: 1133.17
  finished: '2026-12-18T09:04:31+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:1333973a8ff23172a295986bf05684fbe1d0ad32cee3bf4c99b98a8983901e52
  policy.yaml: sha256:c177ab783c9adae4320e64b6af61fae3e87087feaef84607b116f3a55530150e
  scenario.yaml: sha256:c87a46a795dd5d7ece791cfc5c63887e867062a52f86e7c48d26963d649acb4d
  train.yaml: sha256:871eefc8436a12a050023a2afb8c84fcf10fdc2da945196834b2f7f1a5ac64c6
