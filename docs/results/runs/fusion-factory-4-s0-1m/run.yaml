# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: fusion
algo: PPO
policy: MlpPolicy
name: fusion-factory-4-s0-1m
command: hhamr train fusion --config configs/train/fusion-factory-4.yaml --seed 0
  --timesteps 1000000 --out /tmp/fzlong --name fusion-factory-4-s0-1m --no-progress
seed: 0
timesteps: 1007616
wall_seconds: 1432.1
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
  mean_reward: 9.075000000000001
  best_timesteps: 437472
  best_mean_reward: 10.6875
  evaluations: 16
reference_eval:
  what: 'action 0 in residual mode: eq. (3)''s weights within the floor'
  mean_reward: 7.775
  std_reward: 0.5761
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
git_commit: 9526c45d9101aaa6617a189d5eba156972aa9217
history:
- command: hhamr train fusion --config configs/train/fusion-factory-4.yaml --seed
    0 --timesteps 1000000 --out /tmp/fzlong --name fusion-factory-4-s0-1m --no-progress
  seed: 0
  timesteps: 1000000
  wall_seconds: 1432.1
  finished: '2026-12-18T05:15:17+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:9c366dc74bb474d77a99ed077dc5594d09d56e8e5a862650f8e09632f03d2b9d
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:7d4c2ec8bde429e03c4b99901bbe04a0d114144a4c43b28090836097d7714ed4
  policy.yaml: sha256:89c679386f4708700c9781254e1ff1834c33bb83b5abab46c3fab01699f5c6cd
  scenario.yaml: sha256:fe95e005410d77e7ec91f5f64afc24ff8dcab51264608b92656bc3904e79d468
  train.yaml: sha256:965655edc0bec6b0e5eca1922bf0d52063b13568a06d010a447bbf5026805268
