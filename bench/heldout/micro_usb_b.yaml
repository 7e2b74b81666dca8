# Held out: a connector no default was tuned on, for judging dependability (bench/README.md).
name: micro_usb_b
description: >
  Insert a USB Micro-B plug into its receptacle, 0.1 mm clearance per side. Sizes approximately
  after the USB Micro-B receptacle drawing of the Micro-USB cable and connector specification:
  a trapezoidal opening 6.9 mm wide at the bottom, 5.6 mm at the top and 1.85 mm high, 5.6 mm
  deep, around a 5.0 x 0.6 mm contact tongue standing 4.6 mm from the floor and sitting 0.2 mm
  above the opening's centre. The plug is the shell: the opening 0.1 mm smaller per side, with a
  slot the tongue plus 0.1 mm per side. The latch barbs are left out.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the receptacle; the grasp varies by +-0.2 mm and +-1 deg about z
  and the plug may slip in the fingers.
success: >
  The shell's tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, usb, single_hole, shell, trapezoid, tight, heldout]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: dark_grey

socket:
  color: light_grey
  holes:
    - profile: {kind: trapezoid, width_mm: 6.9, top_width_mm: 5.6, height_mm: 1.85}
      depth_mm: 5.6
      posts:   # the contact tongue
        - profile: {kind: rectangle, width_mm: 5.0, height_mm: 0.6}
          offset_mm: [0.0, 0.2]
          height_mm: 4.6

plug:
  clearance_mm: 0.1
  body_size_mm: [11, 7, 20]   # the overmould the fingers hold
  color: black
  mass_kg: 0.008
