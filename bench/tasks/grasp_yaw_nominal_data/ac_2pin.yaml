# Two-blade AC plug (NEMA 1-15 style): two flat blades 12.7 mm apart must enter two slots at once.
name: ac_2pin
description: >
  Insert a two-blade AC plug into a wall outlet, 0.4 mm clearance per side. The 2.4 x 7.2 mm slots
  are 12.7 mm apart and 15 mm deep, around flat 1.6 x 6.4 mm blades.
  Two pins make the task sensitive to rotation about z as well as position.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the outlet; the grasp varies by +-0.2 mm and +-1 deg about z and
  the plug may slip in the fingers.
success: >
  Both blade tips are less than 1 mm above their fully inserted height within 10 s.
tags: [connector, power, multi_hole]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: white

socket:
  color: dark_grey
  holes:
    - profile: {kind: rectangle, width_mm: 2.4, height_mm: 7.2}
      offset_mm: [-6.35, 0]
      depth_mm: 15
    - profile: {kind: rectangle, width_mm: 2.4, height_mm: 7.2}
      offset_mm: [6.35, 0]
      depth_mm: 15

plug:
  clearance_mm: 0.4
  body_size_mm: [28, 18, 20]
  color: black
  mass_kg: 0.04

# The grasp-angle data with each turned iteration's targets about the nominal L_final, where
# a trial with a turned grasp starts: 100 labeled iterations at each of the grasp yaws 0, +15
# and -15 deg, tested within +-45 deg.
collection:
  iterations: 300
  grasp_yaws_deg: [0, 15, -15]
  grasp_yaws_centre: nominal
evaluation:
  grasp_yaw_deg: 45
