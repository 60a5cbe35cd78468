# train config of this run (from configs/train/tiny-dense-end-to-end.yaml, command-line overrides applied)
kind: end-to-end
name: null
description: null
algo: PPO
policy: MlpPolicy
n_timesteps: 1000000
seed: 0
device: cpu
torch_threads: 1
env:
  scenario: tiny-dense
  n_envs: 8
  max_cycles: null
  kwargs:
    robot: 0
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
  batch_size: 256
  n_epochs: 5
  learning_rate: 0.0003
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  policy_kwargs:
    net_arch:
    - 64
    - 64
    activation_fn: tanh
eval:
  freq: 50000
  n_episodes: 8
  n_envs: 4
  seed_offset: 1000000
  max_cycles: null
  deterministic: true
checkpoint:
  freq: 100000
  keep: 3
imitation: null
