# DC barrel connector: a 5.5 mm sleeve slides into the jack around its 2.0 mm centre pin.
name: dc12v
description: >
  Insert a 5.5 / 2.1 mm DC barrel plug (IEC 60130-10 type A sizes) into its jack: a 5.8 mm bore,
  10 mm deep, with a 2.0 mm centre pin standing 8.5 mm from its floor. The plug is a sleeve,
  5.5 mm outside; its bore is the centre pin plus the clearance, 0.15 mm per side on both walls
  (a real plug's 2.1 mm bore leaves 0.05 mm around the pin). Bore, barrel and pin are drawn
  with 8 edges a circle, so that the sleeve is exact in Bullet
  (docs/decisions/0002-holes-with-lobes-and-posts.md).
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the jack; the grasp varies by +-0.2 mm and +-1 deg about z and
  the plug may slip in the fingers.
success: >
  The sleeve's tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, power, single_hole, round, sleeve, tight]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: black
  holes:
    - profile: {kind: circle, diameter_mm: 5.8}
      depth_mm: 10
      curve_segments: 8   # the sleeve in few enough boxes to be exact
      posts:   # the jack's centre pin
        - profile: {kind: circle, diameter_mm: 2.0}
          height_mm: 8.5

plug:
  clearance_mm: 0.15
  pin_length_mm: 14
  body_size_mm: [10, 10, 22]
  color: black
  mass_kg: 0.01

# The same connector, its residual loop searching the face where a press stalls (decisions/0031).
execution:
  face_search_mm: 0.6
