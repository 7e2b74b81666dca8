# The benchmark recipe trained for a third of its steps, the learned policy only: a network
# that misses, for testing what execution can recover (docs/results/face_search.md).
name: benchmark_steps200
description: >
  The benchmark's collection and evaluation, training stopped at 200 of its 600 steps; the
  learned policy's 200 trials only.
train:
  image_size: 64
  batch_size: 64
  steps: 200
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
  policies: [default]
  trials: 200
  workers: 2
