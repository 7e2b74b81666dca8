# The unlabeled-data experiment at the paper's scale, with as few labeled iterations as the
# paper's 20 labeled samples, where experiments/unlabeled_data.yaml gives 20 iterations
# (docs/results/unlabeled_data.md has what each size leaves to gain).
# `insertionctl experiment bench/studies/unlabeled_few.yaml --out runs/studies/unlabeled_few
# --report docs/results/unlabeled_data/few`.
name: unlabeled_few
description: >
  Unlabeled data with as few labels as the paper's: one and three labeled collection
  iterations of ac_2pin (one grasp, point-sampled views), with and without 150 unlabeled
  samples, trained with the contrastive term at weight 1, or at 0.1 warmed up over the second
  half of the steps, beside the default's training without the term, and the unlabeled
  samples without it; 50 Relation and 50 Delta trials each.
paper: >
  20 labeled samples and 150 unlabeled images on an AC 2-pin plug: with the unlabeled
  images, Relation goes from 20% to 100% and Delta from 70% to 100%.
tasks: [ac_2pin]
recipe: default
seeds: [0]
edits:
  # the arms, collection and evaluation of experiments/unlabeled_data.yaml, at fewer iterations
  collect: {supersample: 1, regrasp: false}
  eval: {policies: [delta, relation], trials: 50, record: 1}
arms:
  - {label: no_term, edits: {collect: {unlabeled: 0}}}
  - {label: term, edits: {collect: {unlabeled: 0}, train: {loss_weights: {contrastive: 1.0}}}}
  - {label: term_unlabeled, edits: {collect: {unlabeled: 150}, train: {loss_weights: {contrastive: 1.0}}}}
  # the control: unlabeled rows share the batches (and the BatchNorm statistics) without the term
  - {label: unlabeled_no_term, edits: {collect: {unlabeled: 150}}}
  # a small weight that comes in once the regression has set the trunk, so it cannot hide the turn early
  - label: term_unlabeled_late
    edits:
      collect: {unlabeled: 150}
      train: {loss_weights: {contrastive: 0.1}, contrastive_from: 0.5}
sweep:
  field: collect.iterations
  values: [1, 3]
  label: labeled collection iterations
small:
  trials: 5
  edits:
    train: {image_size: 32, batch_size: 16, steps: 40, eval_every: 20}
    collect: {image_size: 32}
    eval: {record: 0}
