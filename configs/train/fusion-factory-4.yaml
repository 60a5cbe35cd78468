# Learned fusion on factory-4, residual form (corrections to the logarithm of eq. (3)'s fusion
# weights; action 0 is eq. (3) within the floor 1e-3, policies.learned.fusion), parameter
# sharing over 8 warehouses x 4 robots = 32 slots. The budget and PPO settings are those of
# motivation-factory-4.yaml (8 M robot steps), so the study compares the two learned pieces at
# the same budget; only the initial action noise differs: log_std_init -1.5 (std 0.22 in
# action units, 1.3 in logits at logit_scale 6) instead of -1.0, since one action unit is 6
# logits here (our choice; not tuned).
#
#   hhamr train fusion --config configs/train/fusion-factory-4.yaml --seed 0
kind: fusion
algo: PPO
policy: MlpPolicy
n_timesteps: 8000000
seed: 0
torch_threads: 1
env:
  scenario: factory-4
  n_envs: 8
  max_cycles: 3000          # 5 simulated minutes per episode
  kwargs: {mode: residual, logit_scale: 6.0, floor: 1.0e-3}
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
hyperparameters:
  n_steps: 256              # rollout 256 x 32 slots = 8192 steps
  batch_size: 1024
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.5}
eval: {freq: 500000, n_episodes: 8, n_envs: 2, max_cycles: 3000}
checkpoint: {freq: 2000000}
