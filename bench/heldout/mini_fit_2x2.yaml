# Held out: a connector no default was tuned on, for judging dependability (bench/README.md).
name: mini_fit_2x2
description: >
  Plug a 4-circuit (2 x 2) wire-to-board receptacle housing of the Molex Mini-Fit Jr. kind into
  its PCB header's shroud, 0.2 mm clearance per side. Sizes approximately after the family's
  drawings at its 4.2 mm pitch: a 9.6 x 9.6 mm shroud, 8.5 mm deep, two corners on one side cut
  by 1.8 mm as its polarisation, around four 1.0 mm square pins standing 6 mm from the floor at
  +-2.1 mm. The housing is the shroud's opening 0.2 mm smaller per side, with a cavity around
  each pin, the pin plus 0.2 mm per side. The latch and its ramp are left out.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the header; the grasp varies by +-0.2 mm and +-1 deg about z
  and the housing may slip in the fingers.
success: >
  The housing's face is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, power, single_hole, shell, posts, keyed, heldout]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: green

socket:
  color: white
  holes:
    - profile:
        kind: polygon
        vertices_mm: [[-4.8, -4.8], [4.8, -4.8], [4.8, 3.0], [3.0, 4.8], [-3.0, 4.8], [-4.8, 3.0]]
      depth_mm: 8.5
      posts:   # the header's pins
        - profile: {kind: rectangle, width_mm: 1.0, height_mm: 1.0}
          offset_mm: [-2.1, -2.1]
          height_mm: 6
        - profile: {kind: rectangle, width_mm: 1.0, height_mm: 1.0}
          offset_mm: [2.1, -2.1]
          height_mm: 6
        - profile: {kind: rectangle, width_mm: 1.0, height_mm: 1.0}
          offset_mm: [-2.1, 2.1]
          height_mm: 6
        - profile: {kind: rectangle, width_mm: 1.0, height_mm: 1.0}
          offset_mm: [2.1, 2.1]
          height_mm: 6

plug:
  clearance_mm: 0.2
  body_size_mm: [13, 13, 20]
  color: white
  mass_kg: 0.01
