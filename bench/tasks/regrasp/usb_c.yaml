# tasks/usb_c.yaml with a grasp per collection iteration (collection.regrasp): the supersample study's
# supersampled_regrasp arm. Everything else is that file's, copied.
# USB Type-C: the plug's stadium shell slides into the receptacle around its mid-plate tongue.
name: usb_c
description: >
  Insert a USB Type-C plug into its receptacle, 0.1 mm clearance per side. Sizes after the USB
  Type-C specification (release 2): an 8.34 x 2.56 mm stadium opening, 6.6 mm deep, around a
  6.69 x 0.7 mm tongue standing 5.6 mm from the floor. The plug is the shell: the opening 0.1 mm
  smaller, with a cavity the tongue plus 0.1 mm. Its rounded ends are drawn with 8 edges a
  circle (docs/decisions/0002-holes-with-lobes-and-posts.md).
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the receptacle; the grasp varies by +-0.2 mm and +-1 deg about z
  and the plug may slip in the fingers.
success: >
  The shell's tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, usb, single_hole, shell, tight]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: dark_grey
  holes:
    - profile: {kind: stadium, width_mm: 8.34, height_mm: 2.56}
      depth_mm: 6.6
      curve_segments: 8   # the shell's rounded ends in few enough boxes to be exact
      posts:   # the mid-plate tongue
        - profile: {kind: rectangle, width_mm: 6.69, height_mm: 0.7}
          height_mm: 5.6

plug:
  clearance_mm: 0.1
  body_size_mm: [12, 6, 22]
  color: black
  mass_kg: 0.008

collection:
  regrasp: true  # each labeled iteration its own draw of grasp.noise, labelled against its own L_final
