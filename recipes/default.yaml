# The default recipe: trains in about 10 minutes on 2 CPU cores at 64 px.
name: default
description: >
  Laptop-CPU schedule. One network, all three losses (contrastive + Delta + Relation) with the
  paper's augmentations, batch 64 sharing one augmentation draw.
train:
  image_size: 64
  batch_size: 64
  steps: 600
  lr: 5.0e-4
  eval_every: 100
  loss_weights: {contrastive: 1.0, delta: 1.0, relation: 1.0}
  augment: {regression: 1.0, contrastive: 1.0}
collect:
  workers: 2
