# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: motivation
algo: PPO
policy: MlpPolicy
name: motivation-busy-factory-4-select-s4/best
command: hhamr train motivation --config configs/train/motivation-busy-factory-4-select.yaml
  --seed 4 --out /work/sel-runs --no-progress
seed: 4
timesteps: 160352
wall_seconds: 2005.2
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
last_eval: null
reference_eval: null
selection:
  metric: throughput_per_hour
  n_episodes: 32
  episode_steps: 3000
  seed: 1000004
  rounds: 20
  reference:
    what: the hand-crafted controller (the run's controller config)
    mean: 98.625
    std: 36.0917
  timesteps: 401056
  mean: 118.5
  best_timesteps: 160352
  best_mean: 129.75
  best_folder: best
penalty:
  weight: 0.1
  anneal_steps: 50000
  distance: mean over the action entries of (a - a_hand)^2, a clipped to the space
  a_hand: 0.0
  action_entries: 42
  coefficient_at_end: 0.0
  where: training env only (validation, reference and evaluation envs unpenalised)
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
- command: hhamr train motivation --config configs/train/motivation-busy-factory-4-select.yaml
    --seed 4 --out /work/sel-runs --no-progress
  seed: 4
  timesteps: 100000
  wall_seconds: 553.89
  finished: '2026-12-18T13:57:48+00:00'
- command: hhamr train --resume /work/sel-long/motivation-busy-factory-4-select-s4
    --timesteps 200000 --no-progress
  seed: 4
  timesteps: 200000
  wall_seconds: 974.49
  finished: '2026-12-18T14:42:17+00:00'
- command: hhamr train motivation --resume /work/resumed-400k/motivation-busy-factory-4-select-s4
    --timesteps 100000 --no-progress
  seed: 4
  timesteps: 100000
  wall_seconds: 476.82
  finished: '2026-12-18T18:27:36+00:00'
selected:
  from: motivation-busy-factory-4-select-s4
  metric: throughput_per_hour
  mean: 129.75
  timesteps: 160352
  n_episodes: 32
  seed: 1000004
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:d8cc3ba229f0a6a7753816d8ecc966f293d2fcdb5ceea6ecac37315b47d3f39b
  policy.yaml: sha256:c177ab783c9adae4320e64b6af61fae3e87087feaef84607b116f3a55530150e
  scenario.yaml: sha256:c87a46a795dd5d7ece791cfc5c63887e867062a52f86e7c48d26963d649acb4d
  train.yaml: sha256:144e8759f4be6f3776243c9e3daf830755c713bfc0c89dd746ecc33b3ab4c3ff
