# The baseline's behaviours with one more in the go_to_dock submission. `extends:` reads the
# shipped file and patches it: mappings merge key by key, lists (a submission's behaviours,
# its table) are replaced whole, `imports` are added to the base's.
extends: baseline/behaviours
imports: [./slow_near_obstacles.py]          # relative to this file; allow it by name
behaviours:
  slow: {type: slow_near_obstacles, params: {distance: 0.4}}
  avoid: {params: {safe_distance: 0.3}}      # one parameter changed, the others kept
submissions:
  go_to_dock:
    behaviours: [go_dock, avoid, landmarks, wander, grip_open, slow]
    table:                                   # table[i][j]: index of j with i (eq. 3)
      - [1.0, 0.6, 0.5, 0.0, 1.0, 0.5]
      - [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
      - [0.6, 0.3, 1.0, 0.5, 1.0, 0.5]
      - [0.0, 0.5, 0.0, 1.0, 1.0, 0.5]
      - [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
      - [1.0, 1.0, 1.0, 1.0, 1.0, 1.0]
