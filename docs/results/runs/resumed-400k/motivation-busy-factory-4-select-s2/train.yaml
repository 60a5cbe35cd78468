# train config of this run (from configs/train/motivation-busy-factory-4-select.yaml, command-line overrides applied)
kind: motivation
name: null
description: null
algo: PPO
policy: MlpPolicy
n_timesteps: 100000
seed: 2
device: cpu
torch_threads: 1
env:
  scenario: busy-factory-4
  n_envs: 8
  max_cycles: 6000
  kwargs:
    mode: residual
    decision_period_s: 1.0
    additive: true
    observation: rich
  scenario_overrides:
    rewards.misdelivery: 0.0
    rewards.collision: 0.0
    rewards.battery_out: 0.0
controller:
  config: null
  overrides: {}
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
hyperparameters:
  n_steps: 64
  batch_size: 512
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.98
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -2.0
eval:
  freq: 20000
  n_episodes: 32
  n_envs: 1
  seed_offset: 1000000
  max_cycles: 3000
  deterministic: true
  select_on: throughput_per_hour
checkpoint:
  freq: 0
  keep: 3
imitation: null
penalty:
  weight: 0.1
  anneal_steps: 50000
