# The paper's unlabeled-data experiment: does the contrastive term turn unlabeled samples into
# success when labels are few? `insertionctl experiment unlabeled_data`.
name: unlabeled_data
description: >
  Unlabeled data. 20 labeled collection iterations of ac_2pin and usb, with and without 150 unlabeled
  samples, trained with the contrastive term (weight 1, the paper's: unlabeled samples reach
  the network only through it), beside the default's training without the term, and with
  contrastive views that are not rotated; 50 Relation and 50 Delta trials each.
paper: >
  With the 150 unlabeled samples, Relation goes from 20% to 100% and Delta from 70% to 100%.
# usb beside the paper's outlet: a tighter fit, where labels might be scarcer for the same iterations
tasks: [ac_2pin, usb]
recipe: default
seeds: [0]
edits:
  # one grasp, point-sampled views: the collection its results page was made from (decisions/0027)
  collect: {iterations: 20, supersample: 1, regrasp: false}
  eval: {policies: [delta, relation], trials: 50, record: 1}
arms:
  - {label: no_term, edits: {collect: {unlabeled: 0}}}
  - {label: term, edits: {collect: {unlabeled: 0}, train: {loss_weights: {contrastive: 1.0}}}}
  - {label: term_unlabeled, edits: {collect: {unlabeled: 150}, train: {loss_weights: {contrastive: 1.0}}}}
  # views that keep the scene upright: a rotated view's embedding must match the upright one's,
  # which teaches the trunk to ignore a turn, the very thing Delta must read
  - label: term_unlabeled_upright
    edits:
      collect: {unlabeled: 150}
      train: {loss_weights: {contrastive: 1.0}, augment: {contrastive_rotation_deg: 0}}
small:
  trials: 5
  edits:
    train: {image_size: 32, batch_size: 16, steps: 40, eval_every: 20}
    collect: {image_size: 32, iterations: 10}
    eval: {record: 0}
