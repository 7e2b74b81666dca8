# The default's terms tuned for rotation precision: anti-aliased images, yaw and z weighted in
# the regression losses, twice the default's steps.
# `insertionctl run --task square_peg --recipe precise`
name: precise
description: >
  The default recipe's terms with the Delta and Relation losses weighting z by 2 and yaw by 8
  (labels are normalised per axis) and 1200 steps, on 2 x 2 anti-aliased camera images of one
  grasp for all the data (the collection of decision 0015, made before the default took a
  grasp per iteration). It lowers the yaw error on unseen data, which point-sampled images
  hide under a pixel; check it in closed loop before preferring it to the default
  (docs/decisions/0015-anti-aliasing-and-precise-recipe.md).
train:
  image_size: 64
  batch_size: 64
  steps: 1200
  lr: 5.0e-4
  eval_every: 100
  loss_weights: {contrastive: 0.0, delta: 1.0, relation: 1.0}
  augment: {regression: 1.0, erase: 0.0, random_conv: 0.0}
  axis_weights: {z: 2.0, rz: 8.0}
collect:
  workers: 2
  supersample: 2
  regrasp: false
