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

# The grasp-angle condition of the paper's robustness study: every trial holds the plug at
# an extra yaw drawn uniformly within +-45 deg.
evaluation:
  grasp_yaw_deg: 45
