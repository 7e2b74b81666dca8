# Key and lock, three steps: insert the key, turn the cylinder +90 deg, turn it back.
name: lock_3step
description: >
  Insert a flat key into the keyway of a lock cylinder, turn it +90 deg, then turn it back.
  The keyway is an 8 x 2.5 mm slot, 12 mm deep, in a 9 mm radius cylinder; 0.4 mm clearance.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the keyway; the grasp varies by +-0.2 mm and +-1 deg about z and
  the key may slip in the fingers. The cylinder starts at 0 deg.
success: >
  The key is inserted to within 1 mm of full depth, then each turn brings the cylinder's
  joint angle within 5 deg of its target (+90 deg, then 0 deg), all within 10 s per step.
tags: [lock, multi_step, articulated]

board:
  position_mm: [450, 0, 25]
  # oblong, with the lock off-centre: the wrist cameras turn with the key, so only the board
  # tells them how far it has turned, and a square board centred on the lock looks the same
  # every 90 deg, so a turn could not be told from no turn
  # (docs/decisions/0012-ncc-step-switching.md)
  size_mm: [200, 130, 25]
  color: wood

socket:
  position_mm: [40, -25]
  color: dark_grey
  holes:
    - profile: {kind: rectangle, width_mm: 8, height_mm: 2.5}
      depth_mm: 12
  lock:
    radius_mm: 9
    lower_deg: -5
    upper_deg: 95
    friction_nm: 0.05
    damping_nms: 0.01
    color: brass

plug:
  clearance_mm: 0.4
  body_size_mm: [22, 3, 24]   # the flat key head the fingers pinch
  color: purple
  mass_kg: 0.01

steps:
  - kind: insert
  - {kind: rotate, axis: z, angle_deg: 90, tolerance_deg: 5}
  - {kind: rotate, axis: z, angle_deg: -90, tolerance_deg: 5}

# The paper runs the key and lock with the Relation policy: each step moves from what the
# cameras see towards the step's goal image pair; the similarity to that pair ends a turn.
execution:
  policy: relation
  turn_rate_deg_s: 30
  similarity: ncc
  # at 0.95 the turn back ended a few degrees short of 0, at the edge of its tolerance
  # (docs/decisions/0030-lock-turn-threshold-0.97.md)
  similarity_threshold: 0.97
