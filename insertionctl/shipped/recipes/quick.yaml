# The quickstart: `insertionctl run --task square_peg --recipe quick` runs the whole pipeline
# (collect -> train -> eval) in a few minutes on a laptop CPU. It is a smaller schedule than
# the default, to show the pipeline learning, not to measure a task.
name: quick
description: >
  Short schedule for a first run: fewer collection iterations at 48 px, a short training of the
  default's terms and 30 Delta trials with a fresh grasp each.
train:
  image_size: 48
  batch_size: 32
  steps: 300
  lr: 1.0e-3
  eval_every: 100
  loss_weights: {contrastive: 0.0, delta: 1.0, relation: 1.0}
  augment: {regression: 1.0, erase: 0.0, random_conv: 0.0}
collect:
  iterations: 60
  unlabeled: 0
  workers: 2
  image_size: 48
eval:
  policies: [delta]
  trials: 30
  record: 1
  workers: 2
