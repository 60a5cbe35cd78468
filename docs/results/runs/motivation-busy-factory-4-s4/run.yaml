# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: motivation
algo: PPO
policy: MlpPolicy
name: motivation-busy-factory-4-s4
command: hhamr train motivation --config configs/train/motivation-busy-factory-4.yaml
  --seed 4 --out /tmp/h11c/study
seed: 4
timesteps: 100352
wall_seconds: 773.65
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
  mean_reward: 8.5
  std_reward: 3.5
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
git_commit: 07ce0927c6ba153d55ee6d0006ac65d5b481ee88
history:
- command: hhamr train motivation --config configs/train/motivation-busy-factory-4.yaml
    --seed 4 --out /tmp/h11c/study
  seed: 4
  timesteps: 100000
  wall_seconds: 773.65
  finished: '2026-12-18T09:14:45+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:dd5f8ab7fb63d5bd713958725ae823254198446da220f66921f2181bc9a2cddc
  policy.yaml: sha256:c177ab783c9adae4320e64b6af61fae3e87087feaef84607b116f3a55530150e
  scenario.yaml: sha256:c87a46a795dd5d7ece791cfc5c63887e867062a52f86e7c48d26963d649acb4d
  train.yaml: sha256:3869829591c1d025734e9128ba2decd8a210efa29f0b05641297d2e95974cb14
