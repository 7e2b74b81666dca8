# 3.5 mm audio jack: a round plug into a tight bore.
name: aux
description: >
  Insert a 3.5 mm audio plug (TRS, IEC 60603-11 sizes) into its jack: a 3.7 mm bore, 14 mm deep,
  0.1 mm clearance per side. The plug's rounded tip is not modelled: its shaft is a cylinder.
randomization: >
  Each trial starts from a target sampled uniformly within +-5 mm in x and y, +-5 deg about z
  and 0..10 mm in height around the jack; the grasp varies by +-0.2 mm and +-1 deg about z and
  the plug may slip in the fingers.
success: >
  The plug tip is less than 1 mm above its fully inserted height within 10 s.
tags: [connector, audio, single_hole, round, tight]

board:
  position_mm: [450, 0, 25]
  size_mm: [160, 160, 25]
  color: light_grey

socket:
  color: black
  holes:
    - profile: {kind: circle, diameter_mm: 3.7}
      depth_mm: 14

plug:
  clearance_mm: 0.1
  pin_length_mm: 17
  body_size_mm: [8, 8, 20]   # the moulded grip behind the shaft
  color: dark_grey
  mass_kg: 0.008

# The same connector, its residual loop searching the face where a press stalls (decisions/0031).
execution:
  face_search_mm: 0.6
