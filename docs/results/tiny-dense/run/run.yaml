# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: end-to-end
algo: PPO
policy: MlpPolicy
name: tiny-dense-end-to-end-s0
command: hhamr train end-to-end --config configs/train/tiny-dense-end-to-end.yaml
  --seed 0 --out /tmp/h15runs
seed: 0
timesteps: 1001472
wall_seconds: 4530.74
scenario: tiny-dense
n_envs: 8
slots: 8
env_kwargs:
  robot: 0
normalize: true
last_eval:
  timesteps: 1000000
  mean_reward: 4.161750402433694
  best_timesteps: 950000
  best_mean_reward: 4.172797177759234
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
git_commit: d475e3e29c27d241e1b31ecc6fd7cae672978496
history:
- command: hhamr train end-to-end --config configs/train/tiny-dense-end-to-end.yaml
    --seed 0 --out /tmp/h15runs
  seed: 0
  timesteps: 1000000
  wall_seconds: 4530.74
  finished: '2026-12-18T03:28:49+00:00'
digests:
  controller/baseline.yaml: sha256:7ff5a627428a0d381b60b49eb285e4669cc58bd4e968732d329c388b6c9cadbe
  controller/baseline/behaviours.yaml: sha256:24b6dc1de7cbd272c8a8aa9f3cda9a635a68ffd6ce5e2a60b45220b1bf307580
  controller/baseline/coordination.yaml: sha256:61fe0736268c13cb410e0e81eebc7fc6e2a181f2ba4931a1f661b693bba6ba86
  normalization.npz: sha256:3a9a2f2ffd177ea6e7cb8eed380ec991c3ecbbca62ae02f8642d7665faed3379
  policy.yaml: sha256:ac4c20e0c357474d8da36096ca93a18828eb14ed35f8d34fda160eed48f773da
  scenario.yaml: sha256:5b9cd132fd94e0dd16264864ea9491c9028cea0b206461e20d87d2d432a31a3f
  train.yaml: sha256:4cb6a1d4bb0a5645c538ffbbbb6e4475ed4eef14b83ebea397d8074ef3321d79
