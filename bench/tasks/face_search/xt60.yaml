# Held out: a connector no default was tuned on, for judging dependability.
name: xt60
description: >
  Mate an XT60 battery connector: the female housing into the male's shell. Sizes approximately
  after the Amass XT60 drawing: a 15.6 x 8.0 mm shell opening, 9 mm deep, its two upper corners
  cut by 2.2 mm (the polarity bevels), around two 3.5 mm bullet pins at 7.2 mm pitch standing
  8 mm from the floor. The female housing is the opening 0.15 mm smaller per side, with a bore
  around each pin, the pin plus 0.15 mm.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the shell; the grasp varies by +-0.2 mm and +-1 deg about z and
  the housing may slip in the fingers.
success: >
  The housing's tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, power, single_hole, shell, heldout]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: yellow
  holes:
    - profile:
        kind: polygon
        vertices_mm: [[-7.8, -4.0], [7.8, -4.0], [7.8, 1.8], [5.6, 4.0], [-5.6, 4.0], [-7.8, 1.8]]
      depth_mm: 9
      posts:   # the male contacts
        - profile: {kind: circle, diameter_mm: 3.5}
          offset_mm: [-3.6, 0]
          height_mm: 8
        - profile: {kind: circle, diameter_mm: 3.5}
          offset_mm: [3.6, 0]
          height_mm: 8

plug:
  clearance_mm: 0.15
  body_size_mm: [18, 11, 20]
  color: yellow
  mass_kg: 0.012

# The same connector, its residual loop searching the face where a press stalls (decisions/0031).
execution:
  face_search_mm: 0.6
