# train config of this run (from configs/train/tactic-factory-4-long.yaml, command-line overrides applied)
kind: tactic
name: null
description: null
algo: MaskablePPO
policy: MlpPolicy
n_timesteps: 100000
seed: 0
device: cpu
torch_threads: 1
env:
  scenario: factory-4
  n_envs: 8
  max_cycles: 18000
  kwargs:
    decision: period
    decision_period_s: 5.0
    hint: true
  scenario_overrides: {}
controller:
  config: null
  overrides: {}
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
hyperparameters:
  n_steps: 64
  batch_size: 128
  n_epochs: 5
  learning_rate: 0.0001
  gamma: 0.95
  gae_lambda: 0.95
  clip_range: 0.1
  ent_coef: 0.001
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
eval:
  freq: 10000
  n_episodes: 2
  n_envs: 2
  seed_offset: 1000000
  max_cycles: 18000
  deterministic: true
checkpoint:
  freq: 50000
imitation:
  steps: 16000
  epochs: 10
  batch_size: 256
  learning_rate: 0.001
  fit_value: true
