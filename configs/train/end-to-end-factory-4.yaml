# The end-to-end reference on factory-4: robot 0 under direct velocity control from its raw
# observation (no architecture), robots 1-3 run the baseline. 8 warehouses, one slot each.
# Budget: about 30 minutes on one of 2 CPU cores alone (about 4k steps/s); seed 0 took 2556 s
# sharing the 2 cores with two other trainings.
#
#   hhamr train end-to-end --config configs/train/end-to-end-factory-4.yaml --seed 0
kind: end-to-end
algo: PPO
policy: MlpPolicy
n_timesteps: 6000000
seed: 0
torch_threads: 1
env:
  scenario: factory-4
  n_envs: 8
  max_cycles: 3000
  kwargs: {robot: 0}
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
hyperparameters:
  n_steps: 512              # rollout 512 x 8 slots = 4096 steps
  batch_size: 512
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
eval: {freq: 500000, n_episodes: 4, n_envs: 2, max_cycles: 3000}
checkpoint: {freq: 2000000}
