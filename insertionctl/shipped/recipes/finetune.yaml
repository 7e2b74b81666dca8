# Fine-tuning a pretrained network (the transfer recipe's) on a few iterations of a new task:
# `insertionctl train --task half_circle --recipe finetune --init runs/half_circle/train/checkpoint.pt`
name: finetune
description: >
  Short schedule at a lower learning rate, the Delta and Relation losses, for starting from pretrained
  weights (--init) on a small dataset of the new task.
train:
  image_size: 64
  batch_size: 64
  steps: 150
  lr: 2.0e-4
  warmup_steps: 0
  eval_every: 50
  loss_weights: {contrastive: 0.0, delta: 1.0, relation: 1.0}
  augment: {regression: 1.0, erase: 0.0, random_conv: 0.0}
