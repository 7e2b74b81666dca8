# The paper's schedule: about 1500 repeats of 64-sample batches (192,000 training samples
# including augmentations and relation pairs), 150 backward-learning iterations.
name: paper
description: >
  InsertionNet 2.0 schedule (section "Experimental Setup"): 1500 steps of batch 64 with all
  three losses. Slow on a laptop CPU.
train:
  image_size: 64
  batch_size: 64
  steps: 1500
  lr: 5.0e-4
  eval_every: 250
collect:
  iterations: 150
  unlabeled: 150
  workers: 2
