# Tiny budget (tests, smoke runs): learned fusion weights (residual on eq. 3's weights) on the
# tiny scenario. 2 warehouses x 2 robots = 4 slots; a rollout is n_steps x slots = 32 steps.
kind: fusion
algo: PPO
policy: MlpPolicy
n_timesteps: 64
seed: 0
env:
  scenario: tiny
  n_envs: 2
  max_cycles: 30
  kwargs: {mode: residual}
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
hyperparameters:
  n_steps: 8
  batch_size: 16
  n_epochs: 2
  learning_rate: 3.0e-4
  policy_kwargs: {net_arch: [16, 16]}
eval: {freq: 32, n_episodes: 2, n_envs: 1, max_cycles: 20}
checkpoint: {freq: 32}
