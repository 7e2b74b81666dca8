# The default recipe: a schedule sized for a laptop CPU at 64 px (stage times: docs/results/README.md).
name: default
description: >
  Laptop-CPU schedule. One network with the Delta and Relation losses, batch 64 sharing one
  augmentation draw. The contrastive term, erase and random convolution are off: in this
  simulation they kept the network from learning yaw
  (docs/decisions/0008-no-contrastive-term-by-default.md); the paper recipe has them. Every
  camera image is rendered 2 x 2 points per pixel and averaged, and each labeled iteration
  holds the plug in its own grasp (docs/decisions/0027-supersampled-views-and-a-grasp-per-iteration.md).
train:
  image_size: 64
  batch_size: 64
  steps: 600
  lr: 5.0e-4
  eval_every: 100
  loss_weights: {contrastive: 0.0, delta: 1.0, relation: 1.0}
  augment: {regression: 1.0, erase: 0.0, random_conv: 0.0}
  calibrate: true  # the heads' mean error on plain images, added back (decisions/0023)
collect:
  workers: 2
  # anti-aliased views and a grasp per labeled iteration, so the network reads the plug in the
  # fingers (decisions/0027)
  supersample: 2
  regrasp: true
eval:
  workers: 2
