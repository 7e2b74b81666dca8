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
  # five tasks share the steps: with the default 600, held-out yaw error stayed at the
  # predict-the-mean level (6.3 deg) and Delta inserted 0/20 on square_peg, a training task
  image_size: 64
  batch_size: 64
  steps: 2400
  lr: 5.0e-4
  eval_every: 200
collect:
  workers: 2
eval:
  policies: [relation, delta]
  trials: 50
  record: 2
