# Tiny budget (tests, smoke runs): a learned mission assignment (MaskablePPO) on tiny.
# One slot per warehouse; a decision every second (10 control steps).
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
n_timesteps: 16
seed: 0
env:
  scenario: tiny
  n_envs: 2
  max_cycles: 40
  kwargs: {decision: period, decision_period_s: 1.0}
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
hyperparameters:
  n_steps: 4
  batch_size: 8
  n_epochs: 2
  learning_rate: 3.0e-4
  policy_kwargs: {net_arch: [16, 16]}
eval: {freq: 8, n_episodes: 1, n_envs: 1, max_cycles: 20}
checkpoint: {freq: 0}
