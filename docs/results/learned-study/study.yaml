# The reports of the learned-vs-hand-crafted study that summary.json joins (paths relative to
# this folder). Regenerate summary.json and the tables between the study-summary markers of
# the documents below, from the repository root:
#   python -m train.reporting.study docs/results/learned-study
# A report listed with `include` contributes only those methods, so that a comparison two
# reports share counts once in the study-wide Holm family.
reports:
  - name: factory-4
    scenario: factory-4
    summary: factory-4/summary.json
    include: [hand-crafted, motivation, tactic, tactic-long, both, end-to-end, control-tactic, control-motivation]
    note: >-
      The first study's runs regenerated on throughput inside the controller they were trained
      in (configs/controllers/baseline-queue.yaml, given to every controller), on the first
      study's 20 episodes x 30 min: the hand-crafted rows equal the first study's bit for bit,
      the learned ones within floating-point drift (factory-4/README.md). baseline-today
      (today's default baseline) is not a learned-vs-hand-crafted comparison and is left out.
  - name: fusion-factory-4
    scenario: factory-4
    minutes: 10
    summary: fusion-factory-4-5-seeds/summary.json
    note: >-
      Learned fusion, five training seeds at 1 M of the preset's 8 M robot-steps, and its
      control: the seed-0 report (../fusion-factory-4) and seeds 1-4 on the same episodes,
      joined.
  - name: tactic-dagger-factory-4
    scenario: factory-4
    summary: tactic-dagger-factory-4/summary.json
    note: The event-driven coordinator trained by DAgger (no hint), and its control.
  - name: tactic-clone-factory-4
    scenario: factory-4
    minutes: 10
    summary: tactic-dagger-factory-4-clone/summary-throughput_per_hour.json
    include: [tactic-clone]
    note: >-
      One-shot cloning with DAgger's number of expert labels, on the episodes of
      tactic-dagger-factory-4 (world digests checked); only its own comparison enters the
      study (the other rows are tactic-dagger-factory-4's).
  - name: motivation-busy-factory-4
    scenario: busy-factory-4
    summary: busy-factory-4/summary.json
    note: >-
      Learned motivations set up to win (1 s decisions, additive term, rich observation, gSDE,
      the throughput reward), 5 training seeds of 100 k decisions, and the control.
  - name: tactic-dagger-busy-factory-4
    scenario: busy-factory-4
    minutes: 10
    summary: tactic-dagger-busy-factory-4-5-seeds/summary.json
    note: >-
      The event-driven DAgger coordinator (five training seeds) and its control: the seed-0
      report (tactic-dagger-busy-factory-4/) and seeds 1-4 on the same episodes, joined.
  - name: motivation-busy-select-factory-4
    scenario: busy-factory-4
    summary: busy-factory-4-select/summary.json
    include: [motivation-busy-select, motivation-busy-select-final]
    note: >-
      The same interface and budget with checkpoint selection on throughput (5 rounds of 32
      validation warehouses) and an annealed penalty toward the hand-crafted action, 5 training
      seeds; the selected (best/) and the final policies. Its control equals the hand-crafted
      controller on every episode, as the motivation-busy report's does (the same interface),
      so only the two learned methods enter the study.
  - name: motivation-busy-select-300k-factory-4
    scenario: busy-factory-4
    summary: busy-factory-4-select-300k/summary.json
    note: >-
      The five runs of the selection preset continued to 300 k decisions (3x), the policy
      selected over all 15 validation rounds.
  - name: motivation-busy-select-300k-confirm
    scenario: busy-factory-4
    results: busy-factory-4-select-300k-confirm/results.csv
    headline: throughput_per_hour
    minutes: 10
    methods:
      hand-crafted: [hand-crafted]
      motivation-busy-select-300k: [select-300k-s0, select-300k-s1, select-300k-s2, select-300k-s3, select-300k-s4]
    note: >-
      The same controllers on 80 fresh episodes (batch seed 2000), run after the 16-episode
      report as its confirmation; two calls joined by train.stats join.
documents:
  - README.md
  - ../../learning.md
  - ../../../README.md
# Reports the docs cite that are not in the family: the ablations of the busy-factory-4
# motivation preset (each variant against the full preset, not against the hand-crafted
# controller), and the first study's runs evaluated, without retraining, on other scenarios
# (docs/learning.md, "Generalisation"); their differences are per policy and uncorrected, and
# the docs say so.
excluded:
  - report: ../fusion-factory-4
    why: >-
      the seed-0 call of fusion-factory-4-5-seeds, whose joined rows hold it (the same
      baseline, control and fusion rows): counted there
  - report: tactic-dagger-busy-factory-4
    why: >-
      the seed-0 call of tactic-dagger-busy-factory-4-5-seeds, whose joined rows hold it (the
      same hand-crafted, control and dagger-s0 rows): counted there
  - report: ../learned-factory-4-by-method
    why: >-
      the first study's evaluation on deliveries (relocations included), regenerated on
      throughput by factory-4 (the same runs, episodes and controller): counted there
  - report: busy-factory-4-ablations-3-seeds
    why: >-
      the ablations with a third training seed per variant and of the full preset
      (summary-vs-full.json, its own Holm family), not a learned-vs-hand-crafted comparison
  - report: busy-factory-4-ablations
    why: >-
      the motivation preset with one option switched off, 2 training seeds per variant: each
      variant is compared with the full preset (summary-vs-full.json, its own Holm family), not
      a learned-vs-hand-crafted comparison
  - report: ../generalisation-hetero-6
    why: transfer of the factory-4 runs to another scenario, not a comparison of the study
  - report: ../generalisation-factory-6
    why: transfer of the factory-4 runs to six robots, not a comparison of the study
  - report: ../generalisation-busy-factory-4
    why: transfer of the factory-4 runs to faster arrivals, not a comparison of the study
  - report: ../tiny-dense/eval
    why: the learn-from-scratch preset on tiny-dense, a demonstration, not a study comparison
