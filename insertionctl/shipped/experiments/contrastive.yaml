# The paper's study of the contrastive term: with and without it, at little and at full data,
# on a power plug, a tight connector and a thread. `insertionctl experiment contrastive`
# (results: docs/results/contrastive.md).
name: contrastive
description: >
  The contrastive term. The default recipe with the term off (the default) and on (weight 1),
  on ac_2pin, usb and pulley_triangle, at 20 and 150 labeled collection iterations; 50 Delta
  and 50 Relation trials each.
paper: >
  No difference for Delta; Relation about 20% better with the term, mostly with little data.
tasks: [ac_2pin, usb, pulley_triangle]
recipe: default
seeds: [0]
edits:
  # one grasp, point-sampled views: the collection its results page was made from (decisions/0027)
  collect: {supersample: 1, regrasp: false}
  eval: {policies: [delta, relation], trials: 50, record: 1}
arms:
  - {label: without, edits: {train: {loss_weights: {contrastive: 0.0}}}}
  - {label: with, edits: {train: {loss_weights: {contrastive: 1.0}}}}
sweep:
  field: collect.iterations
  values: [20, 150]
  label: labeled collection iterations
small:
  values: [10, 20]
  trials: 5
  edits:
    train: {image_size: 32, batch_size: 16, steps: 40, eval_every: 20}
    collect: {image_size: 32, unlabeled: 0}
    eval: {record: 0}
