# Half-circle peg: a D-shaped peg whose flat side fixes the orientation about z.
name: half_circle
description: >
  Insert a half-disc peg into a 16 mm half-circle hole, 0.5 mm clearance per side, 15 mm deep.
  The flat side breaks the symmetry, so the peg has exactly one correct orientation about z.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the hole; the grasp varies by +-0.2 mm and +-1 deg about z and
  the peg may slip in the fingers.
success: >
  The peg tip is less than 1 mm above its fully inserted height within 10 s.
tags: [peg, half_circle, single_hole]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: wood

socket:
  color: dark_grey
  holes:
    - profile: {kind: half_circle, diameter_mm: 16}
      depth_mm: 15

plug:
  clearance_mm: 0.5
  body_size_mm: [22, 14, 20]
  color: green
  mass_kg: 0.03
