# configs/train/motivation-busy-factory-4.yaml (the same env, interface, reward, PPO settings
# and budget: its header says what they are and why) with the two pieces that preset lacks:
#   - checkpoint selection on the headline (eval.select_on: throughput_per_hour, train.selection):
#     every 20k decisions the current policy plays 32 held-out warehouse episodes of 5 simulated
#     minutes (batch seed seed + 1,000,000; the study's evaluations use batch seed 1000) through
#     the controller hhamr eval builds from a run folder; best_model.zip and the run folder
#     best/ keep the round with the highest mean throughput per hour (hhamr eval ... RUN/best),
#     selection.npz holds every round and the hand-crafted controller's values on the same
#     episodes; model.zip stays the final policy;
#   - an annealed penalty toward the hand-crafted action (penalty, train.penalty), on the
#     training env only: reward - lambda(t) * mean((a - a_hand)^2), a_hand = 0 (gain 1, term 0),
#     lambda linear from 0.1 to 0 over the first half of the budget (50k decisions).
#     Our choice of 0.1, not tuned: the reward of a decision is the team's throughput in that
#     second, about 0.03 at ~115 per hour, so the initial exploration noise (log_std_init -2:
#     std 0.135, d ~ 0.018) costs ~6 % of it and a policy 0.3 away from the hand-crafted action
#     on every entry (d = 0.09) ~30 %.
#
# Cost (measured at reduced size on the 2-core machine shared with other evaluations, load
# average 7-8, so contended): a selection round of 32 warehouses ran 300 control steps in 10.8 s
# and 900 in 26.5 s with the learned controller (26 ms per step of the 32-warehouse batch),
# the hand-crafted reference 4.8 s and 15.8 s (18 ms per step); scaled to 3000 steps, a round
# is ~80 s and the reference (once per run) ~55 s, so 5 rounds add ~7-8 minutes to a training
# whose 100k decisions took 774-1133 s for the busy preset's seeds (run.yaml of
# docs/results/runs/motivation-busy-factory-4-s*). Smoke run (not shipped; under nice -n 15 on
# the same shared machine): `--timesteps 4096` (which scales eval.freq to 819 steps and
# anneal_steps to 2048) trained and made 5 selection rounds and the reference, 6 x 32 episodes
# of 3000 steps, in 375 s (wall_seconds of its run.yaml), about 55-60 s per 32-episode round.
#
# The study's runs (seeds 0-4, 100 k decisions, about 500 s each with two trainings at a time):
# docs/results/runs/motivation-busy-factory-4-select-sS, evaluated by
# configs/eval/learned-study-busy-select.yaml; continued to 300 k decisions
# (docs/results/runs/resumed-300k/, configs/eval/learned-study-busy-select-300k.yaml); the
# results: docs/learning.md, "Checkpoint selection, the penalty and the budget".
#
#   hhamr train motivation --config configs/train/motivation-busy-factory-4-select.yaml --seed 0
#   hhamr eval --preset learned-study-busy-select --out out/busy-factory-4-select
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
eval: {freq: 20000, n_episodes: 32, max_cycles: 3000, select_on: throughput_per_hour}
penalty: {weight: 0.1, anneal_steps: 50000}
checkpoint: {freq: 0}
