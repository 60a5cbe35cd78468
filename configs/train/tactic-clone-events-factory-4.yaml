# The one-shot-cloning comparison of tactic-dagger-factory-4.yaml: the same env, observation
# (no hint), network and number of expert labels (4 x 14400 env steps, all by the expert: about
# four 10-minute episodes of 16 warehouses), fitted once (imitation.method: clone) instead of by
# DAgger's iterations; no PPO afterwards.
#
#   hhamr train tactic --config configs/train/tactic-clone-events-factory-4.yaml --seed 0 \
#       --out docs/results/runs --name tactic-dagger-factory-4-clone-s0
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
n_timesteps: 0
seed: 0
torch_threads: 1
env:
  scenario: factory-4
  n_envs: 16
  max_cycles: 6000          # 10 simulated minutes, the evaluation length
  kwargs: {decision: events, max_interval_s: 30.0, hint: false}
normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
imitation:
  method: clone
  steps: 57600
  epochs: 20
  batch_size: 256
  learning_rate: 1.0e-3
  fit_value: false
hyperparameters:
  n_steps: 64               # (PPO fine-tuning only) rollout 64 x 16 slots
  batch_size: 256
  n_epochs: 5
  learning_rate: 1.0e-4
  gamma: 0.95
  clip_range: 0.1
  policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
eval: {freq: 0}
checkpoint: {freq: 0}
