# train config of this run (from configs/train/tactic-dagger-busy-factory-4.yaml, command-line overrides applied)
kind: tactic
name: null
description: null
algo: MaskablePPO
policy: MlpPolicy
n_timesteps: 0
seed: 1
device: cpu
torch_threads: 1
env:
  scenario: busy-factory-4
  n_envs: 16
  max_cycles: 6000
  kwargs:
    decision: events
    max_interval_s: 30.0
    hint: false
  scenario_overrides: {}
controller:
  config: null
  overrides: {}
normalize:
  norm_obs: true
  norm_reward: false
  clip_obs: 10.0
hyperparameters:
  n_steps: 64
  batch_size: 256
  n_epochs: 5
  learning_rate: 0.0001
  gamma: 0.95
  clip_range: 0.1
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
eval:
  freq: 0
  n_episodes: 2
  n_envs: 1
  seed_offset: 1000000
  max_cycles: null
  deterministic: true
checkpoint:
  freq: 0
  keep: 3
imitation:
  method: dagger
  steps: 14400
  epochs: 20
  batch_size: 256
  learning_rate: 0.001
  fit_value: false
  iterations: 4
  beta_schedule: exponential
  beta_p: 0.5
