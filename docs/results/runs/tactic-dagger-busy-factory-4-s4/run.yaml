# hhamr training run (policies.learned.runs describes the folder)
format: hhamr-run
version: 2
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
name: tactic-dagger-busy-factory-4-s4
command: hhamr train tactic --config configs/train/tactic-dagger-busy-factory-4.yaml
  --seed 4 --out /work/runs-new --no-progress
seed: 4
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
  steps: 4523
  epochs: 20
  accuracy: 0.9917
  nll: 0.0934
  wall_seconds: 365.27
  history:
  - iteration: 0
    beta: 1.0
    decisions: 1118
    learner_decisions: 0
    learner_agreement: null
    accuracy: 0.9913
    nll: 0.0897
  - iteration: 1
    beta: 0.5
    decisions: 1149
    learner_decisions: 2200
    learner_agreement: 0.9486
    accuracy: 0.9902
    nll: 0.108
  - iteration: 2
    beta: 0.25
    decisions: 1132
    learner_decisions: 3388
    learner_agreement: 0.8784
    accuracy: 0.9914
    nll: 0.1013
  - iteration: 3
    beta: 0.125
    decisions: 1124
    learner_decisions: 3996
    learner_agreement: 0.8053
    accuracy: 0.9917
    nll: 0.0934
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
    --seed 4 --out /work/runs-new --no-progress
  seed: 4
  timesteps: 0
  wall_seconds: 0.0
  finished: '2026-12-18T16:51:22+00:00'
digests:
  controller/baseline.yaml: sha256:f34620cfc2839f88f9875a9831d603d60ced4dfd2681b78b12dd59f1a0e111c3
  controller/baseline/behaviours.yaml: sha256:832c438004b757d4101ef0e819250556a0e804b75bfecc5b81a12dc342648ec4
  controller/baseline/coordination-paper.yaml: sha256:d4d0234dfbe8201b77035144ee38c246974fbaa84c7da70c7cf216e0d28981bb
  normalization.npz: sha256:7789fe01b6f9497ae5565c0ff5fe6e5be84c533360f7ff6b61acde086bc418d3
  policy.yaml: sha256:61c7f7870e6b879237161061bcd890fe3672feee912404e648c30643adb3f0ac
  scenario.yaml: sha256:995251ef159a4fb6c7001ce665f2066fe03622a44e01e8287c4fff991f20b84b
  train.yaml: sha256:1ce23da05b6247c10181b444bf778dfc633e81461686d28916d5983207a1631d
