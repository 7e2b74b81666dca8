# The default training, evaluated against the classical baselines on the same trial seeds:
# `insertionctl run --task usb --recipe compare`. Collect and train stages are the default
# recipe's (same keys), so a run folder made with `default` is reused.
name: compare
description: >
  Default collection and training; 100 trials each of the Delta policy, straight descent,
  force-guided spiral search and the oracle.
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
  policies: [delta, straight, spiral, oracle]
  trials: 100
  record: 2
