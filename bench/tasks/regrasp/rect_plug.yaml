# bench/heldout/rect_plug.yaml with a grasp per collection iteration (collection.regrasp): the supersample study's
# supersampled_regrasp arm. Everything else is that file's, copied.
# Held out: a connector no default was tuned on, for judging dependability (bench/README.md).
name: rect_plug
description: >
  Insert a plain rectangular plug, 11.7 x 8.0 mm, into a 12.2 x 8.5 mm opening 12 mm deep,
  0.25 mm clearance per side (the body of a common board-to-wire housing).
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the opening; the grasp varies by +-0.2 mm and +-1 deg about z and
  the plug may slip in the fingers.
success: >
  The plug tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, single_hole, heldout]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: black
  holes:
    - profile: {kind: rectangle, width_mm: 12.2, height_mm: 8.5}
      depth_mm: 12

plug:
  clearance_mm: 0.25
  body_size_mm: [16, 12, 20]
  color: orange
  mass_kg: 0.015

collection:
  regrasp: true  # each labeled iteration its own draw of grasp.noise, labelled against its own L_final
