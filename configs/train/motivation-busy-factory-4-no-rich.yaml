# Ablation of configs/train/motivation-busy-factory-4.yaml (whose header says what every
# setting is and why): the same env, reward, PPO settings and 100 k-decision budget, with the
# default observation (the belief state only) instead of the rich one (without the last tick's
# hand-crafted motivations and fatigue factors, the dock queue level and the teammates'
# messages). Evaluated with the full preset's seeds on the same episodes
# (configs/eval/learned-study-busy-ablations.yaml).
#
#   hhamr train motivation --config configs/train/motivation-busy-factory-4-no-rich.yaml --seed 0
kind: motivation
algo: PPO
policy: MlpPolicy
n_timesteps: 100000
seed: 0
torch_threads: 1
env:
  scenario: busy-factory-4
  n_envs: 8
  max_cycles: 6000          # 10 simulated minutes per episode
  kwargs: {mode: residual, decision_period_s: 1.0, additive: true}
  scenario_overrides:       # THROUGHPUT_REWARDS: the reward counts the headline metric
    rewards.misdelivery: 0.0
    rewards.collision: 0.0
    rewards.battery_out: 0.0
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
hyperparameters:
  n_steps: 64               # rollout 64 decisions x 32 slots = 2048 steps (64 s per slot)
  batch_size: 512
  n_epochs: 5
  learning_rate: 3.0e-4
  gamma: 0.98               # per 1 s decision: 0.998 per tick
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  use_sde: true
  sde_sample_freq: 8
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh, log_std_init: -2.0}
eval: {freq: 100000, n_episodes: 8, n_envs: 8, max_cycles: 3000}
checkpoint: {freq: 0}
