# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
name: tactic-dagger-busy-factory-4-s3
command: hhamr train tactic --config configs/train/tactic-dagger-busy-factory-4.yaml
  --seed 3 --out /work/runs-new --no-progress
seed: 3
timesteps: 0
wall_seconds: 0.0
scenario: busy-factory-4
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
  steps: 4474
  epochs: 20
  accuracy: 0.9899
  nll: 0.1004
  wall_seconds: 399.66
  history:
  - iteration: 0
    beta: 1.0
    decisions: 1122
    learner_decisions: 0
    learner_agreement: null
    accuracy: 0.9926
    nll: 0.0905
  - iteration: 1
    beta: 0.5
    decisions: 1118
    learner_decisions: 2236
    learner_agreement: 0.9615
    accuracy: 0.9926
    nll: 0.0769
  - iteration: 2
    beta: 0.25
    decisions: 1125
    learner_decisions: 3416
    learner_agreement: 0.9157
    accuracy: 0.9929
    nll: 0.0799
  - iteration: 3
    beta: 0.125
    decisions: 1109
    learner_decisions: 3892
    learner_agreement: 0.8592
    accuracy: 0.9899
    nll: 0.1004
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
- command: hhamr train tactic --config configs/train/tactic-dagger-busy-factory-4.yaml
    --seed 3 --out /work/runs-new --no-progress
  seed: 3
  timesteps: 0
  wall_seconds: 0.0
  finished: '2026-12-18T16:44:56+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:3ef0afeee0a9f1488614a2c29a1f234379537357634549e8b3a959e3d039caac
  policy.yaml: sha256:61c7f7870e6b879237161061bcd890fe3672feee912404e648c30643adb3f0ac
  scenario.yaml: sha256:995251ef159a4fb6c7001ce665f2066fe03622a44e01e8287c4fff991f20b84b
  train.yaml: sha256:c4f18eb9394428a1ee1a09d8ff6608d4bc431c70a2fc7bb7432497b292833b6c
