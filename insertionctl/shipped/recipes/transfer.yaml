# One-shot transfer (paper section "Transferability"): one network trained on every shipped
# task except the one being run, then evaluated on that held-out task, which gave no data.
# Relation is given only the held-out task's final-state image pair; Delta runs on the same
# trial seeds beside it. `insertionctl run --task half_circle --recipe transfer`
name: transfer
description: >
  Train on all shipped tasks but the run's task (default collection of each), then evaluate
  Relation (one goal image pair) and Delta on the held-out task, 50 trials each.
hold_out: true
train:
  # four times the default's steps, as every other shipped task shares them; the default's terms, because
  # the paper's contrastive term, erase and random convolution kept held-out yaw unlearned
  # here too (docs/decisions/0008-no-contrastive-term-by-default.md)
  image_size: 64
  batch_size: 64
  steps: 2400
  lr: 5.0e-4
  eval_every: 200
  loss_weights: {contrastive: 0.0, delta: 1.0, relation: 1.0}
  augment: {regression: 1.0, erase: 0.0, random_conv: 0.0}
collect:
  workers: 2
  supersample: 2  # the default collection of each task (decisions/0027)
  regrasp: true
eval:
  policies: [relation, delta]
  trials: 50
  record: 2
