# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
name: tactic-dagger-factory-4-clone-s0
command: hhamr train tactic --config configs/train/tactic-clone-events-factory-4.yaml
  --seed 0 --out docs/results/runs --name tactic-dagger-factory-4-clone-s0
seed: 0
timesteps: 0
wall_seconds: 0.0
scenario: factory-4
n_envs: 16
slots: 16
env_kwargs:
  decision: events
  max_interval_s: 30.0
  hint: false
normalize: true
last_eval: null
reference_eval: null
imitation:
  steps: 4320
  epochs: 20
  accuracy: 0.9933
  nll: 0.0743
  wall_seconds: 184.57
versions:
  python: 3.11.7
  hhamr: 0.1.0
  numpy: 2.4.6
  torch: 2.13.0+cpu
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  gymnasium: 1.4.0
git_commit: 4a2f3365c8030a8ada11ab8111af57acfdb3ff3b
history:
- command: hhamr train tactic --config configs/train/tactic-clone-events-factory-4.yaml
    --seed 0 --out docs/results/runs --name tactic-dagger-factory-4-clone-s0
  seed: 0
  timesteps: 0
  wall_seconds: 0.0
  finished: '2026-12-18T09:19:20+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:512c48c56c82159f6ce4bab620254a79a470dbed2bdf42687c081979c6555bba
  policy.yaml: sha256:61c7f7870e6b879237161061bcd890fe3672feee912404e648c30643adb3f0ac
  scenario.yaml: sha256:fe95e005410d77e7ec91f5f64afc24ff8dcab51264608b92656bc3904e79d468
  train.yaml: sha256:89039edeeb7da728f0cd8d50d65198e44103bcb7ea9de38121b09e081f0b03bc
