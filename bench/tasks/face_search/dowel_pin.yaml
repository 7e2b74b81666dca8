# Held out: a part no default was tuned on, for judging dependability.
name: dowel_pin
description: >
  Press a 5 mm dowel pin (ISO 2338 sizes) into a 5.4 mm drilled hole, 12 mm deep, 0.2 mm
  clearance per side: the small round pin in a tight bore, where yaw does not matter and x and
  y must be well under the clearance.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the hole; the grasp varies by +-0.2 mm and +-1 deg about z and
  the pin may slip in the fingers.
success: >
  The pin's tip is less than 1 mm above its fully inserted height within 10 s.
tags: [peg, round, single_hole, tight, heldout]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: wood

socket:
  color: dark_grey
  holes:
    - profile: {kind: circle, diameter_mm: 5.4}
      depth_mm: 12

plug:
  clearance_mm: 0.2
  pin_length_mm: 16
  body_size_mm: [10, 10, 20]
  color: light_grey
  mass_kg: 0.01

# The same connector, its residual loop searching the face where a press stalls (decisions/0031).
execution:
  face_search_mm: 0.6
