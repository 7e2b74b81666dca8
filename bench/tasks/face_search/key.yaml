# A pin-tumbler key into its warded keyway: a thin, non-convex blade.
name: key
description: >
  Insert a house key into its keyway, 0.15 mm clearance per side: a single straight insert, no
  turn. The keyway is a 1.2 x 8.8 mm slot, 20 mm deep, with three ward grooves (a common
  five-pin cylinder's blade size): 0.8 x 2.5 mm on the right at the top, 0.8 x 2.5 mm on the left
  at the middle, 0.7 x 1.5 mm on the right at the bottom. The blade is the same outline 0.15 mm
  smaller; the key's bow is the body the fingers hold.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the keyway; the grasp varies by +-0.2 mm and +-1 deg about z and
  the key may slip in the fingers.
success: >
  The blade's tip is less than 1 mm above its fully inserted height within 10 s.
tags: [key, single_hole, non_convex, tight]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: brass

socket:
  color: dark_grey
  # sharp: along the wards' seams a bevel keeps square tops anyway, and its thin wedges beside
  # the blade's thin ward pins gave Bullet false contacts (docs/decisions/0005-entry-chamfers.md)
  chamfer_mm: 0
  holes:
    - profile: {kind: rectangle, width_mm: 1.2, height_mm: 8.8}
      depth_mm: 20
      lobes:   # the ward grooves
        - profile: {kind: rectangle, width_mm: 0.8, height_mm: 2.5}
          offset_mm: [0.9, 2.4]
        - profile: {kind: rectangle, width_mm: 0.8, height_mm: 2.5}
          offset_mm: [-0.9, -0.4]
        - profile: {kind: rectangle, width_mm: 0.7, height_mm: 1.5}
          offset_mm: [0.85, -3.2]

plug:
  clearance_mm: 0.15
  body_size_mm: [4, 22, 22]   # the bow
  color: [0.8, 0.8, 0.82, 1.0]
  mass_kg: 0.01

# The same connector, its residual loop searching the face where a press stalls (decisions/0031).
execution:
  face_search_mm: 0.6
