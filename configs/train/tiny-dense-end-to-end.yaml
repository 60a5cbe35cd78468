# A preset that learns visibly from scratch: the end-to-end policy (one robot, raw observation
# to velocity and grip, no architecture) on tiny-dense (60 s episodes, freight always waiting,
# pick-up and approach shaping; configs/scenarios/tiny-dense.yaml). 8 warehouses, one slot each.
# Its measured learning curve and the expected returns at 50k and 1M steps are in
# docs/learning.md ("A preset that learns from scratch"; docs/results/tiny-dense).
#
#   hhamr train end-to-end --config configs/train/tiny-dense-end-to-end.yaml --seed 0
kind: end-to-end
algo: PPO
policy: MlpPolicy
n_timesteps: 1000000
seed: 0
torch_threads: 1
env:
  scenario: tiny-dense
  n_envs: 8
  kwargs: {robot: 0}
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
hyperparameters:
  n_steps: 256              # rollout 256 x 8 slots = 2048 steps
  batch_size: 256
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  ent_coef: 0.0
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
eval: {freq: 50000, n_episodes: 8, n_envs: 4}
checkpoint: {freq: 100000}
