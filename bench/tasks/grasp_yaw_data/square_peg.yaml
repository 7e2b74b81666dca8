# Square peg: the cubical "thread / pulley" peg of InsertionNet 2.0, a 12 mm square peg with
# slightly rounded edges going into a 13 mm square hole.
name: square_peg
description: >
  Insert a 12 mm square peg into a 13 mm square hole, 0.5 mm clearance per side, 15 mm deep.
  The square profile means the peg must also be aligned about z within a few degrees.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the hole; the grasp varies by +-0.2 mm and +-1 deg about z and
  the peg may slip in the fingers.
success: >
  The peg tip is less than 1 mm above its fully inserted height within 10 s.
tags: [peg, square, single_hole]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: wood
  friction: 0.8

socket:
  color: dark_grey
  holes:
    - profile: {kind: rounded_rectangle, width_mm: 13, height_mm: 13, corner_radius_mm: 1.0}
      depth_mm: 15

plug:
  clearance_mm: 0.5
  body_size_mm: [20, 20, 20]
  color: blue
  mass_kg: 0.03

# The matching data of the grasp-angle study, as the paper collects it: 100 labeled
# iterations at each of the grasp yaws 0, +15 and -15 deg, tested within +-45 deg. Each turned
# iteration's targets are drawn about its own grasp's L_final, not the default's nominal one.
collection:
  iterations: 300
  grasp_yaws_deg: [0, 15, -15]
  grasp_yaws_centre: grasp
evaluation:
  grasp_yaw_deg: 45
