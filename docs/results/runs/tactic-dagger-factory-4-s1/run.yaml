# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
name: tactic-dagger-factory-4-s1
command: hhamr train tactic --config configs/train/tactic-dagger-factory-4.yaml --seed
  1 --out docs/results/runs
seed: 1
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
  method: dagger
  iterations: 4
  beta_schedule: exponential
  beta_p: 0.5
  betas:
  - 1.0
  - 0.5
  - 0.25
  - 0.125
  steps: 4410
  epochs: 20
  accuracy: 0.9933
  nll: 0.0864
  wall_seconds: 1300.09
  history:
  - iteration: 0
    beta: 1.0
    decisions: 1108
    learner_decisions: 0
    learner_agreement: null
    accuracy: 0.9917
    nll: 0.0893
  - iteration: 1
    beta: 0.5
    decisions: 1099
    learner_decisions: 2100
    learner_agreement: 0.9719
    accuracy: 0.9943
    nll: 0.0658
  - iteration: 2
    beta: 0.25
    decisions: 1104
    learner_decisions: 3264
    learner_agreement: 0.9004
    accuracy: 0.9931
    nll: 0.0802
  - iteration: 3
    beta: 0.125
    decisions: 1099
    learner_decisions: 3868
    learner_agreement: 0.8534
    accuracy: 0.9933
    nll: 0.0864
versions:
  python: 3.11.7
  hhamr: 0.1.0
  numpy: 2.4.6
  torch: 2.13.0+cpu
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  gymnasium: 1.4.0
git_commit: b7314c2333fbff9989326d7b0ec721def702db61
history:
- command: hhamr train tactic --config configs/train/tactic-dagger-factory-4.yaml
    --seed 1 --out docs/results/runs
  seed: 1
  timesteps: 0
  wall_seconds: 0.0
  finished: '2026-12-18T08:52:38+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:902496c3d9185534adb4490b97ce3a0939c605d1bae8ae3056bce59471885e08
  policy.yaml: sha256:61c7f7870e6b879237161061bcd890fe3672feee912404e648c30643adb3f0ac
  scenario.yaml: sha256:fe95e005410d77e7ec91f5f64afc24ff8dcab51264608b92656bc3904e79d468
  train.yaml: sha256:d532d23c8ab371169aba9abe7c9805bde3d62396148b0b91eb4df1db2a76be3b
