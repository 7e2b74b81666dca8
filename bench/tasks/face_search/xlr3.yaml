# Held out: a connector no default was tuned on, for judging dependability.
name: xlr3
description: >
  Plug a 3-pole XLR cable connector (female) into a male panel receptacle. Sizes approximately
  after a typical panel receptacle drawing (IEC 61076-2-103 layout): a 15.9 mm round shell,
  11 mm deep, around three 1.6 mm contacts standing 9 mm from the floor, pins 1 and 2 on either
  side above the centre and pin 3 below it, so the outline is round and only the contacts set
  the turn. The female insert is the shell's bore 0.3 mm smaller per side, with a bore around
  each contact, the contact plus 0.3 mm. The latch and its keyway are left out.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the receptacle; the grasp varies by +-0.2 mm and +-1 deg about z
  and the connector may slip in the fingers.
success: >
  The insert's face is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, audio, single_hole, round, posts, heldout]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: dark_grey

socket:
  color: light_grey
  holes:
    - profile: {kind: circle, diameter_mm: 15.9}
      depth_mm: 11
      posts:   # the receptacle's contacts
        - profile: {kind: circle, diameter_mm: 1.6}
          offset_mm: [-3.9, 2.2]
          height_mm: 9
        - profile: {kind: circle, diameter_mm: 1.6}
          offset_mm: [3.9, 2.2]
          height_mm: 9
        - profile: {kind: circle, diameter_mm: 1.6}
          offset_mm: [0, -4.5]
          height_mm: 9

plug:
  clearance_mm: 0.3
  pin_length_mm: 14
  body_size_mm: [19, 19, 24]
  color: black
  mass_kg: 0.03

# The same connector, its residual loop searching the face where a press stalls (decisions/0031).
execution:
  face_search_mm: 0.6
