# tasks/rj45.yaml with a grasp per collection iteration (collection.regrasp): the supersample study's
# supersampled_regrasp arm. Everything else is that file's, copied.
# RJ45 (8P8C): the plug body with its latch enters the jack's notched opening.
name: rj45
description: >
  Insert an RJ45 (8P8C) plug into its jack, 0.15 mm clearance per side. Sizes after IEC 60603-7:
  the opening is 11.9 x 6.9 mm with a 3.4 x 1.6 mm notch for the latch on its upper side, 15 mm
  deep; the plug body and latch are the same outline 0.15 mm smaller. The latch is rigid here
  (a real one flexes and clicks in).
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the jack; the grasp varies by +-0.2 mm and +-1 deg about z and
  the plug may slip in the fingers.
success: >
  The plug tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, network, single_hole, non_convex, tight]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: dark_grey
  holes:
    - profile: {kind: rectangle, width_mm: 11.9, height_mm: 6.9}
      depth_mm: 15
      lobes:   # the latch notch
        - profile: {kind: rectangle, width_mm: 3.4, height_mm: 1.6}
          offset_mm: [0, 4.25]

plug:
  clearance_mm: 0.15
  body_size_mm: [16, 12, 20]
  color: [0.85, 0.9, 0.95, 1.0]
  mass_kg: 0.01

collection:
  regrasp: true  # each labeled iteration its own draw of grasp.noise, labelled against its own L_final
