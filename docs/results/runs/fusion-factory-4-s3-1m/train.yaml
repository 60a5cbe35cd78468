# train config of this run (from configs/train/fusion-factory-4.yaml, command-line overrides applied)
kind: fusion
name: null
description: null
algo: PPO
policy: MlpPolicy
n_timesteps: 1000000
seed: 3
device: cpu
torch_threads: 1
env:
  scenario: factory-4
  n_envs: 8
  max_cycles: 3000
  kwargs:
    mode: residual
    logit_scale: 6.0
    floor: 0.001
  scenario_overrides: {}
controller:
  config: null
  overrides: {}
normalize:
  norm_obs: true
  norm_reward: true
  clip_obs: 10.0
hyperparameters:
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
    log_std_init: -1.5
eval:
  freq: 62500
  n_episodes: 8
  n_envs: 2
  seed_offset: 1000000
  max_cycles: 3000
  deterministic: true
checkpoint:
  freq: 250000
  keep: 3
imitation: null
