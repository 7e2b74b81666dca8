# The 16-task benchmark, the analogue of the paper's Fig. 5:
# `insertionctl run tasks/*.yaml --seeds 0,1 --recipe benchmark --out runs/bench`, then
# `insertionctl report runs/bench --out docs/results/benchmark` (or `bench/benchmark.py`).
# Collect and train are the default recipe's, copied exactly, so their stage keys are the
# default's and a run folder made with `default` is reused; only the evaluation differs.
name: benchmark
description: >
  Default collection and training, per task and training seed; 200 trials each of the task's
  learned policy, force-guided spiral search (the classical baseline) and the oracle (the
  floor of time and force). The target is the paper's: the learned policy succeeds in at
  least 97.5% of trials on every seed, with a mean peak contact force at most a third of
  the spiral search's.
train:
  image_size: 64
  batch_size: 64
  steps: 600
  lr: 5.0e-4
  eval_every: 100
  loss_weights: {contrastive: 0.0, delta: 1.0, relation: 1.0}
  augment: {regression: 1.0, erase: 0.0, random_conv: 0.0}
  calibrate: true  # the heads' mean error on plain images, added back (decisions/0023)
collect:
  workers: 2
  # anti-aliased views and a grasp per labeled iteration, so the network reads the plug in the
  # fingers (decisions/0027)
  supersample: 2
  regrasp: true
eval:
  policies: [default, spiral, oracle]
  trials: 200
  workers: 2
