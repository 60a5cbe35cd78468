# Not a behaviours file by itself: the first half of behaviours-contact.yaml, which extends it.
# It takes the shipped behaviours (behaviours.yaml), adds the bumper back-off `bump` and removes
# the displacements, the avoidance and `hold`, which behaviours-contact.yaml declares again,
# unchanged and in their order, after `bump`. Why: the most motivated behaviour of a tick (the
# column of eq. 3) is the first declared among those of highest motivation, and in a contact a
# displacement (motivation 1 short of its goal) and the avoidance (1 within its stop distance)
# are as motivated as the back-off; declared first, the back-off wins those ties. `hold` moves
# with the avoidance so that the two keep their order (they tie in the waiting submissions).
extends: behaviours.yaml
imports: [policies.baseline.contact]
remove:
  - behaviours.go_dock
  - behaviours.go_box
  - behaviours.go_charger
  - behaviours.go_parking
  - behaviours.go_dispatch
  - behaviours.avoid
  - behaviours.hold
  - behaviours.go_stock

behaviours:
  # Fatigue: a back-off that keeps being needed (contacts less than clear_time apart) fades out
  # after 4 s and is blocked for 10 s, so a robot pinned where it cannot back off goes back to
  # the other behaviours of its submission and cannot loop.
  bump:
    type: bumper_back_off
    params: {speed: 0.15, turn_speed: 1.0, hold_time: 1.0, clear_time: 5.0}
    fatigue: {rise_time: 0.0, fatigue_time: 4.0, fall_time: 1.0, block_time: 10.0}
