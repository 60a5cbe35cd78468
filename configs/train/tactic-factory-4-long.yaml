# A learned group coordinator on factory-4 trained on 30-minute episodes (the evaluation
# length) instead of 5: as tactic-factory-4.yaml otherwise. With 5-minute episodes no robot's
# battery falls below about half, so the coordinator never learns when to send robots to
# charge; the long episodes put those states into its training data.
#
# The preset it derives from: a learned group coordinator on factory-4 (MaskablePPO; the
# tactic's resource restrictions are the action masks): a decision every 5 s, the robots run
# the baseline in between.
# 8 warehouses, one slot each. The coordinator observes the hand-crafted coordinator's
# assignment (hint) and starts by cloning it (imitation: 16k decisions), then PPO improves on
# it with a small step size so that the first updates do not undo the clone.
# Budget: about 30 minutes on one of 2 CPU cores (seeds 0 and 1: 1863 s and 1387 s of PPO plus
# about 3 minutes of imitation, sharing the 2 cores with other trainings: each decision is 50
# control steps of 8 warehouses).
#
#   hhamr train tactic --config configs/train/tactic-factory-4-long.yaml --seed 0
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
n_timesteps: 100000
seed: 0
torch_threads: 1
env:
  scenario: factory-4
  n_envs: 8
  max_cycles: 18000         # 30 simulated minutes = 360 decisions per episode
  kwargs: {decision: period, decision_period_s: 5.0, hint: true}
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
imitation: {steps: 16000, epochs: 10, batch_size: 256, learning_rate: 1.0e-3}
hyperparameters:
  n_steps: 64               # rollout 64 x 8 slots = 512 decisions
  batch_size: 128
  n_epochs: 5
  learning_rate: 1.0e-4
  gamma: 0.95               # per decision (5 s): a horizon of about 100 s
  gae_lambda: 0.95
  clip_range: 0.1
  ent_coef: 0.001
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
eval: {freq: 10000, n_episodes: 2, n_envs: 2, max_cycles: 18000}
checkpoint: {freq: 50000}
