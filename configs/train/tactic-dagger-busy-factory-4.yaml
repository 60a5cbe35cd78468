# As tactic-dagger-factory-4.yaml on busy-factory-4, the factory with headroom (heavy 0.08/s,
# normal 0.04/s arrivals). A learned group coordinator that decides when the hand-crafted one
# would (decision: events: on the coordinator's decision events, at most 30 s apart), trained by
# DAgger (train.imitation.dagger; Ross et al. 2011) alone: 4 rollouts of 16 warehouses for
# about one 10-minute episode each (14400 env steps: ~900 steps of 16 slots), the first by the
# expert (the hand-crafted coordinator), then the beta-mixture with beta 0.5, 0.25, 0.125;
# every visited decision labelled with the expert's assignment, aggregated, refitted.
# n_timesteps: 0: no PPO afterwards (raise it to fine-tune; the hyperparameters are there for
# that). The observation has no hint (hint: false): with the hand-crafted assignment in the
# observation, cloning is copying one input, and there is nothing for DAgger to correct; here
# the policy must infer the assignment from batteries, loads, missions, dock levels and the
# plan's tactic.
# Wall time on a shared 2-core machine (run.yaml: imitation.wall_seconds): 1143 s for seed 0.
#
#   hhamr train tactic --config configs/train/tactic-dagger-busy-factory-4.yaml --seed 0 \
#       --out docs/results/runs
kind: tactic
algo: MaskablePPO
policy: MlpPolicy
n_timesteps: 0
seed: 0
torch_threads: 1
env:
  scenario: busy-factory-4
  n_envs: 16
  max_cycles: 6000          # 10 simulated minutes, the evaluation length
  kwargs: {decision: events, max_interval_s: 30.0, hint: false}
normalize: {norm_obs: true, norm_reward: false, clip_obs: 10.0}
imitation:
  method: dagger
  iterations: 4
  steps: 14400
  beta_schedule: exponential
  beta_p: 0.5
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
