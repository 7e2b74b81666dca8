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
  # five tasks share the steps. Measured with the paper's contrastive term and erase /
  # random convolution on: at 600 steps held-out yaw stayed at the predict-the-mean level and
  # Delta inserted 0/20 on square_peg, a training task; at 2400 one-shot Relation gave 49/50
  # once and 3/50 on a re-run. With the default's terms (below): 50/50 and 47/50 on two
  # training seeds (README, "Transfer and fine-tuning")
  image_size: 64
  batch_size: 64
  steps: 2400
  lr: 5.0e-4
  eval_every: 200
  loss_weights: {contrastive: 0.0, delta: 1.0, relation: 1.0}
  augment: {regression: 1.0, erase: 0.0, random_conv: 0.0}
collect:
  workers: 2
eval:
  policies: [relation, delta]
  trials: 50
  record: 2
