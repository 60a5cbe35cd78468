# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: end-to-end
algo: PPO
policy: MlpPolicy
name: tiny-dense-end-to-end-s0
command: hhamr train end-to-end --config tiny-dense-end-to-end --timesteps 50000 --seed
  0 --out /tmp/h15short --no-progress
seed: 0
timesteps: 51200
wall_seconds: 478.35
scenario: tiny-dense
n_envs: 8
slots: 8
env_kwargs:
  robot: 0
normalize: true
last_eval:
  timesteps: 49920
  mean_reward: 0.3624683591284834
  best_timesteps: 47424
  best_mean_reward: 0.427962278217761
  evaluations: 20
reference_eval: null
versions:
  python: 3.11.7
  hhamr: 0.1.0
  numpy: 2.4.6
  torch: 2.13.0+cpu
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  gymnasium: 1.4.0
git_commit: 127364e5929b61bd893b9fe503c49f8a83ea550b
history:
- command: hhamr train end-to-end --config tiny-dense-end-to-end --timesteps 50000
    --seed 0 --out /tmp/h15short --no-progress
  seed: 0
  timesteps: 50000
  wall_seconds: 478.35
  finished: '2026-12-18T03:40:34+00:00'
digests:
  controller/baseline.yaml: sha256:e84a37c1fa691fb8d3765e3bd001a2e65cf0f3d2cadefc9ebfcbfedbf77005c6
  controller/baseline/behaviours.yaml: sha256:9c366dc74bb474d77a99ed077dc5594d09d56e8e5a862650f8e09632f03d2b9d
  controller/baseline/coordination.yaml: sha256:9bb54a2a6a61ef36c59b4a5640cc35afbcc6927407830415efdd218bd1659a11
  normalization.npz: sha256:baa129646736e60faa6411c8f40c5f9a4c59b2d603e0e8e7885b35766115a88e
  policy.yaml: sha256:ac4c20e0c357474d8da36096ca93a18828eb14ed35f8d34fda160eed48f773da
  scenario.yaml: sha256:5b9cd132fd94e0dd16264864ea9491c9028cea0b206461e20d87d2d432a31a3f
  train.yaml: sha256:faba70a7395fe6fece2c1717b8dec8c3cd32a974e4a3908304bef071f9b96a87
