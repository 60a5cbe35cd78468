# The learned-motivation study on busy-factory-4 (the factory with headroom): 5 training seeds
# of configs/train/motivation-busy-factory-4.yaml (semi-MDP decisions every 1 s, additive
# residual, rich observation, gSDE, the throughput reward), each trained policy compared with
# the hand-crafted baseline on the same held-out 10-minute episodes (batch seed 1000).
#
#   hhamr sweep --config configs/sweep/learning-study-busy.yaml --out runs/sweep-learning-busy
#
# Cost: one trial is one training (100k decisions; run.yaml of the shipped runs
# docs/results/runs/motivation-busy-factory-4-s*/ records the wall time on a shared 2-core
# machine) plus its evaluation (the baseline and the policy, 8 episodes of 6,000 ticks). The
# shipped runs were trained with sequential `hhamr train` instead (the same config and seeds),
# and evaluated together by configs/eval/learned-study-busy.yaml, which reports the
# method-level statistics (summary.json).
description: >-
  Training seeds of the learned motivations set up to win (semi-MDP 1 s decisions, additive
  residual, rich observation, gSDE, throughput reward) on busy-factory-4, each trained policy
  compared with the hand-crafted baseline on the same 8 held-out 10-minute episodes.
train:
  kind: motivation
  config: motivation-busy-factory-4
eval:
  scenario: busy-factory-4
  controllers: [baseline]
  seeds: 8
  minutes: 10
  seed: 1000
grid:
  train.seed: [0, 1, 2, 3, 4]
# the sweep engine reports no throughput column; the held-out return of each training run
# is the team's throughput while alive (the reward is THROUGHPUT_REWARDS)
metric: train/mean_reward
mode: max
cpus_per_trial: 1
max_concurrent: 1
