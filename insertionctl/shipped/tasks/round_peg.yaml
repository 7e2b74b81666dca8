# Round peg: a 12 mm cylinder into a 13 mm bore, the rotation-invariant baseline task.
name: round_peg
description: >
  Insert a 12 mm round peg into a 13 mm round hole, 0.5 mm clearance per side, 15 mm deep.
  The round profile makes the rotation about z irrelevant; only x, y and tilt matter.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the hole; the grasp varies by +-0.2 mm and the peg may slip.
success: >
  The peg tip is less than 1 mm above its fully inserted height within 10 s.
tags: [peg, round, single_hole]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: wood

socket:
  color: dark_grey
  holes:
    - profile: {kind: circle, diameter_mm: 13}
      depth_mm: 15

plug:
  clearance_mm: 0.5
  body_size_mm: [20, 20, 20]
  color: red
  mass_kg: 0.03
