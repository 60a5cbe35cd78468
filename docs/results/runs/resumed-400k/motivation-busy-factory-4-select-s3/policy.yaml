# the policy of this run, described for a load that runs no code from the folder
# (policies.learned.runfiles; weights: the policy.pth entry of model.zip)
format: hhamr-policy
version: 1
algo: PPO
policy: MlpPolicy
weights: model.zip:policy.pth
observation_space:
  type: Box
  shape: [146]
  dtype: float32
  low: [-10.0, -10.0, -1.0, -1.0, 0.0, 0.0, -1.0, -1.0, 0.0, -1.0, -1.0, -1.0, -1.0, 0.0, -1.0, -1.0,
    0.0, -1.0, -1.0, -1.0, -1.0, 0.0, -1.0, -1.0, 0.0, -1.0, -1.0, 0.0, -1.0, -1.0, 0.0, -1.0, -1.0, -1.0,
    -1.0, 0.0, -1.0, -1.0, 0.0, -1.0, -1.0, -1.0, -1.0, 0.0, -1.0, -1.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
  high: [10.0, 10.0, 1.0, 1.0, 1000.0, 1000.0, 1.0, 1.0, 1000.0, 1.0, 1.0, 1.0, 1.0, 1000.0, 1.0, 1.0,
    1000.0, 1.0, 1.0, 1.0, 1.0, 1000.0, 1.0, 1.0, 1000.0, 1.0, 1.0, 1000.0, 1.0, 1.0, 1000.0, 1.0, 1.0,
    1.0, 1.0, 1000.0, 1.0, 1.0, 1000.0, 1.0, 1.0, 1.0, 1.0, 1000.0, 1.0, 1.0, 1000.0, 1.0, 1.0, 1.0, 1.0,
    1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1000.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
    1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
    1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
    1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0,
    1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1000.0, 1.0, 1.0, 1.0, 1.0]
action_space:
  type: Box
  shape: [42]
  dtype: float32
  low: -1.0
  high: 1.0
policy_kwargs:
  net_arch: [64, 64]
  activation_fn: Tanh
  ortho_init: true
  use_sde: true
  log_std_init: -2.0
  full_std: true
  use_expln: false
  squash_output: false
  features_extractor_class: FlattenExtractor
  features_extractor_kwargs: {}
  share_features_extractor: true
  normalize_images: true
  optimizer_class: Adam
  optimizer_kwargs: {eps: 1.0e-05}
normalization: {file: normalization.npz, norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0,
  gamma: 0.98, epsilon: 1.0e-08}
