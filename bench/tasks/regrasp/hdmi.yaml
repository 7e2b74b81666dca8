# tasks/hdmi.yaml with a grasp per collection iteration (collection.regrasp): the supersample study's
# supersampled_regrasp arm. Everything else is that file's, copied.
# HDMI type A: the plug's shell slides into the receptacle around its contact tongue.
name: hdmi
description: >
  Insert an HDMI type A plug into its receptacle, 0.15 mm clearance per side. Sizes after the
  HDMI 1.4 type A drawing: a 14.2 x 4.75 mm opening with its two lower corners cut by 1.4 mm,
  9.5 mm deep, and a 10.5 x 1.5 mm contact tongue standing 8 mm from the floor, 0.4 mm above the
  opening's centre. The plug is the shell: the opening 0.15 mm smaller, with a cavity the tongue
  plus 0.15 mm.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the receptacle; the grasp varies by +-0.2 mm and +-1 deg about z
  and the plug may slip in the fingers.
success: >
  The shell's tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, video, single_hole, shell, tight]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: black
  holes:
    - profile:
        kind: polygon
        vertices_mm: [[-7.1, -0.975], [-5.7, -2.375], [5.7, -2.375], [7.1, -0.975], [7.1, 2.375], [-7.1, 2.375]]
      depth_mm: 9.5
      posts:   # the contact tongue
        - profile: {kind: rectangle, width_mm: 10.5, height_mm: 1.5}
          offset_mm: [0, 0.4]
          height_mm: 8

plug:
  clearance_mm: 0.15
  body_size_mm: [20, 9, 20]
  color: black
  mass_kg: 0.015

collection:
  regrasp: true  # each labeled iteration its own draw of grasp.noise, labelled against its own L_final
