# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: fusion
algo: PPO
policy: MlpPolicy
name: fusion-factory-4-s3-1m
command: hhamr train fusion --config configs/train/fusion-factory-4.yaml --seed 3
  --timesteps 1000000 --out /work/runs-new --name fusion-factory-4-s3-1m --no-progress
seed: 3
timesteps: 1007616
wall_seconds: 1678.41
scenario: factory-4
n_envs: 8
slots: 32
env_kwargs:
  mode: residual
  logit_scale: 6.0
  floor: 0.001
normalize: true
last_eval:
  timesteps: 999936
  mean_reward: 8.8875
  best_timesteps: 874944
  best_mean_reward: 10.125
  evaluations: 16
reference_eval:
  what: 'action 0 in residual mode: eq. (3)''s weights within the floor'
  mean_reward: 9.4375
  std_reward: 0.2176
  n_episodes: 8
  mean_length: 3000.0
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
- command: hhamr train fusion --config configs/train/fusion-factory-4.yaml --seed
    3 --timesteps 1000000 --out /work/runs-new --name fusion-factory-4-s3-1m --no-progress
  seed: 3
  timesteps: 1000000
  wall_seconds: 1678.41
  finished: '2026-12-18T17:42:36+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:f0552772e62d8b38adb4aa18a1d549a7526ad649ab035e5aa00b7f9dc8e82bf6
  policy.yaml: sha256:89c679386f4708700c9781254e1ff1834c33bb83b5abab46c3fab01699f5c6cd
  scenario.yaml: sha256:fe95e005410d77e7ec91f5f64afc24ff8dcab51264608b92656bc3904e79d468
  train.yaml: sha256:33cb76700a44498915182a9fc7338b609317387740e36dc09f0af257ae0815e5
