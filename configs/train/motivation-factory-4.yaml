# Learned motivations on factory-4, residual form (a gain in [0, 2] on the paper's hand-crafted
# motivation functions; gain 1 is the baseline), parameter sharing over 8 warehouses x 4 robots
# = 32 slots. Budget: about 23 minutes on one of 2 CPU cores (seeds 0 and 1: 1372 s and 1325 s,
# about 6k robot steps/s, each sharing the 2 cores with two other trainings; run.yaml records
# the wall time); evaluation on held-out seeds every 500k steps.
#
#   hhamr train motivation --config configs/train/motivation-factory-4.yaml --seed 0
kind: motivation
algo: PPO
policy: MlpPolicy
n_timesteps: 8000000
seed: 0
torch_threads: 1
env:
  scenario: factory-4
  n_envs: 8
  max_cycles: 3000          # 5 simulated minutes per episode
  kwargs: {mode: residual}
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
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -1.0}
eval: {freq: 500000, n_episodes: 8, n_envs: 2, max_cycles: 3000}
checkpoint: {freq: 2000000}
