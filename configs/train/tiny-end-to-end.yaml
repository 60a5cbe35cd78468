# Tiny budget (tests, smoke runs): the end-to-end reference on tiny (robot 0 driven by the
# policy from its raw observation, robot 1 by the baseline).
kind: end-to-end
algo: PPO
policy: MlpPolicy
n_timesteps: 32
seed: 0
env:
  scenario: tiny
  n_envs: 2
  max_cycles: 30
  kwargs: {robot: 0}
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
hyperparameters:
  n_steps: 8
  batch_size: 16
  n_epochs: 2
  policy_kwargs: {net_arch: [16, 16]}
eval: {freq: 16, n_episodes: 1, n_envs: 1, max_cycles: 20}
checkpoint: {freq: 0}
