# The paper's Fig. 6: success and time against the amount of labeled data.
# `insertionctl experiment sample_efficiency` (results: docs/results/sample_efficiency.md).
name: sample_efficiency
description: >
  Sample efficiency. The default recipe trained on 1 to 200 labeled collection iterations
  (Algorithm 1), without unlabeled samples, then 50 fresh-grasp Delta trials per size: on
  ac_2pin, as the paper, and on the tight usb.
paper: >
  Fig. 6 (ac_2pin): 100% success from 40 samples on, with the mean time falling until about
  150 samples.
tasks: [ac_2pin, usb]
recipe: default
seeds: [0]
edits:
  # one grasp, point-sampled views: the collection its results page was made from (decisions/0027)
  collect: {unlabeled: 0, supersample: 1, regrasp: false}
  eval: {policies: [delta], trials: 50, record: 1}
sweep:
  field: collect.iterations
  values: [1, 2, 3, 5, 10, 15, 20, 25, 30, 50, 100, 200]
  label: labeled collection iterations
small:
  values: [10, 20]
  trials: 5
  edits:
    train: {image_size: 32, batch_size: 16, steps: 40, eval_every: 20}
    collect: {image_size: 32}
    eval: {record: 0}
