# A learned group coordinator on factory-4 (MaskablePPO; the tactic's resource restrictions
# are the action masks): a decision every 5 s, the robots run the baseline in between.
# 8 warehouses, one slot each. Budget: about 30 minutes on 2 CPU cores (about 130 decisions/s
# measured on a shared 2-core machine: each is 50 control steps of 8 warehouses).
#
#   hhamr train tactic --config configs/train/tactic-factory-4.yaml --seed 0
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
n_timesteps: 200000
seed: 0
torch_threads: 1
env:
  scenario: factory-4
  n_envs: 8
  max_cycles: 3000          # 5 simulated minutes = 60 decisions per episode
  kwargs: {decision: period, decision_period_s: 5.0}
normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
hyperparameters:
  n_steps: 64               # rollout 64 x 8 slots = 512 decisions
  batch_size: 128
  n_epochs: 10
  learning_rate: 3.0e-4
  gamma: 0.95               # per decision (5 s): a horizon of about 100 s
  gae_lambda: 0.95
  ent_coef: 0.01
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
eval: {freq: 10000, n_episodes: 4, n_envs: 2, max_cycles: 3000}
checkpoint: {freq: 50000}
