# Learned motivations on busy-factory-4 (the factory with headroom), with the interface set up
# to win (policies.learned.vec.MotivationVecEnv, "Interface options"):
#   - semi-MDP decisions every 1 s (10 ticks), the step's reward the sum of its ticks';
#     gamma 0.98 per decision = 0.98 ** (1/10) = 0.998 per tick (a ~50 s horizon at 10 Hz,
#     instead of 0.99 per tick's ~10 s, for a ~90 s delivery cycle);
#   - an additive residual: motivation clip(gain * m_base + add, 0, 1);
#   - the rich observation: belief state + last tick's hand-crafted motivations and fatigue
#     factors, the dock queue level, summaries of the teammates' messages;
#   - gSDE exploration (use_sde, the noise resampled every 8 decisions = 8 s, so that it is
#     not averaged away by fusion and the acceleration limits);
#   - training episodes of 10 simulated minutes, the length of the study's evaluation
#     episodes (configs/eval/learned-study-busy.yaml), initial batteries as the scenario's;
#   - the reward is the headline: THROUGHPUT_REWARDS (train.metrics: delivery 1, dispatch 1,
#     every other weight 0), so a robot's return is the team's throughput while it was alive.
# Not in it: an annealed penalty toward the hand-crafted action (docs/learning.md says why).
#
# Budget: 100k decisions per seed (1M robot ticks; 8 warehouses x 4 robots = 32 slots): a much
# reduced budget, 1/8 of the factory-4 preset's 8M robot steps and about 1/80 of the issue's
# 10x, so that 5 seeds (at most two at a time) trained within the time there was on a shared,
# contended 2-core machine (run.yaml records the wall time). No checkpoint selection: one
# evaluation at the end on held-out 5-minute episodes, n_episodes 8 of which SB3 counts robot
# slots, so 2 warehouses x 4 robots (the issue asks for >= 32 episodes to select among
# checkpoints; with a budget this small each would cost a large part of the training), so
# model.zip, which evaluations load, is the final policy.
#
#   hhamr train motivation --config configs/train/motivation-busy-factory-4.yaml --seed 0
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
  kwargs: {mode: residual, decision_period_s: 1.0, additive: true, observation: rich}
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
