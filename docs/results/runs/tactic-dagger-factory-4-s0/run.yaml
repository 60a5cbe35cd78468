# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
name: tactic-dagger-factory-4-s0
command: hhamr train tactic --config configs/train/tactic-dagger-factory-4.yaml --seed
  0 --out docs/results/runs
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
  method: dagger
  iterations: 4
  beta_schedule: exponential
  beta_p: 0.5
  betas:
  - 1.0
  - 0.5
  - 0.25
  - 0.125
  steps: 4424
  epochs: 20
  accuracy: 0.9916
  nll: 0.0938
  wall_seconds: 919.79
  history:
  - iteration: 0
    beta: 1.0
    decisions: 1121
    learner_decisions: 0
    learner_agreement: null
    accuracy: 0.9933
    nll: 0.0745
  - iteration: 1
    beta: 0.5
    decisions: 1101
    learner_decisions: 2196
    learner_agreement: 0.9663
    accuracy: 0.9935
    nll: 0.0704
  - iteration: 2
    beta: 0.25
    decisions: 1105
    learner_decisions: 3332
    learner_agreement: 0.9226
    accuracy: 0.9919
    nll: 0.0809
  - iteration: 3
    beta: 0.125
    decisions: 1097
    learner_decisions: 3864
    learner_agreement: 0.8566
    accuracy: 0.9916
    nll: 0.0938
versions:
  python: 3.11.7
  hhamr: 0.1.0
  numpy: 2.4.6
  torch: 2.13.0+cpu
  stable-baselines3: 2.9.2
  sb3-contrib: 2.9.2
  gymnasium: 1.4.0
git_commit: 1bed2f70f62c7199fe0fbbc74562f8ca07c25d64
history:
- command: hhamr train tactic --config configs/train/tactic-dagger-factory-4.yaml
    --seed 0 --out docs/results/runs
  seed: 0
  timesteps: 0
  wall_seconds: 0.0
  finished: '2026-12-18T08:29:40+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:1526af81c80f02b548439e955504ba984cddd9449abcab3dd9c8c7f2cf8d763f
  policy.yaml: sha256:61c7f7870e6b879237161061bcd890fe3672feee912404e648c30643adb3f0ac
  scenario.yaml: sha256:fe95e005410d77e7ec91f5f64afc24ff8dcab51264608b92656bc3904e79d468
  train.yaml: sha256:a4bc0c3eb165643aa2622d898d9a7e671d49c3b449f7d60c4ac48cc3c8466d10
