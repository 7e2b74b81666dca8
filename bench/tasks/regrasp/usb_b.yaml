# bench/heldout/usb_b.yaml with a grasp per collection iteration (collection.regrasp): the supersample study's
# supersampled_regrasp arm. Everything else is that file's, copied.
# Held out: a connector no default was tuned on, for judging dependability (bench/README.md).
name: usb_b
description: >
  Insert a USB type B plug into its receptacle, 0.2 mm clearance per side. Sizes approximately
  after the USB 2.0 standard-B receptacle: a 12.0 x 10.5 mm opening, 10 mm deep, its two upper
  corners cut by 1.3 mm, around an 8.0 x 7.0 mm contact block standing 8 mm from the floor. The
  plug is the shell: the opening 0.2 mm smaller, with a cavity the block plus 0.2 mm.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the receptacle; the grasp varies by +-0.2 mm and +-1 deg about z
  and the plug may slip in the fingers.
success: >
  The shell's tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, usb, single_hole, shell, heldout]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: black
  holes:
    - profile:
        kind: polygon
        vertices_mm: [[-6.0, -5.25], [6.0, -5.25], [6.0, 3.95], [4.7, 5.25], [-4.7, 5.25], [-6.0, 3.95]]
      depth_mm: 10
      posts:   # the contact block
        - profile: {kind: rectangle, width_mm: 8.0, height_mm: 7.0}
          height_mm: 8

plug:
  clearance_mm: 0.2
  body_size_mm: [16, 15, 22]
  color: dark_grey
  mass_kg: 0.015

collection:
  regrasp: true  # each labeled iteration its own draw of grasp.noise, labelled against its own L_final
