# USB-A: the flat plug shell into a receptacle; tight clearance and a thin, wide profile.
name: usb
description: >
  Insert a USB-A plug into its receptacle: a 12.5 x 4.6 mm rectangular opening, 12 mm deep,
  with 0.3 mm clearance per side. The plug must be aligned about z to within about 1 deg.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the receptacle; the grasp varies by +-0.2 mm and +-1 deg about z
  and the plug may slip in the fingers.
success: >
  The plug shell tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, usb, single_hole, tight]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: black
  holes:
    - profile: {kind: rectangle, width_mm: 12.5, height_mm: 4.6}
      depth_mm: 12

plug:
  clearance_mm: 0.3
  body_size_mm: [16, 8, 25]   # the moulded grip around the shell
  color: blue
  mass_kg: 0.01

# The grasp-angle data with each turned iteration's targets about the nominal L_final, where
# a trial with a turned grasp starts: 100 labeled iterations at each of the grasp yaws 0, +15
# and -15 deg, tested within +-45 deg.
collection:
  iterations: 300
  grasp_yaws_deg: [0, 15, -15]
  grasp_yaws_centre: nominal
evaluation:
  grasp_yaw_deg: 45
