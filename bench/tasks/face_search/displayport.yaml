# Held out: a connector no default was tuned on, for judging dependability (bench/README.md).
name: displayport
description: >
  Insert a full-size DisplayPort plug into its receptacle, 0.15 mm clearance per side. Sizes
  approximately after the VESA DisplayPort receptacle: a 16.4 x 5.0 mm opening, 9 mm deep, one
  upper corner cut by 1.5 mm (the keying bevel), around a 12.0 x 1.1 mm contact tongue standing
  7.5 mm from the floor, 0.3 mm above the opening's centre line. The plug is the shell: the
  opening 0.15 mm smaller, with a cavity the tongue plus 0.15 mm.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the receptacle; the grasp varies by +-0.2 mm and +-1 deg about z
  and the plug may slip in the fingers.
success: >
  The shell's tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, single_hole, shell, heldout]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: black
  holes:
    - profile:
        kind: polygon
        vertices_mm: [[-8.2, -2.5], [8.2, -2.5], [8.2, 2.5], [-6.7, 2.5], [-8.2, 1.0]]
      depth_mm: 9
      posts:   # the contact tongue
        - profile: {kind: rectangle, width_mm: 12.0, height_mm: 1.1}
          offset_mm: [0.0, 0.3]
          height_mm: 7.5

plug:
  clearance_mm: 0.15
  body_size_mm: [22, 11, 22]
  color: dark_grey
  mass_kg: 0.02

# The same connector, its residual loop searching the face where a press stalls (decisions/0031).
execution:
  face_search_mm: 0.6
