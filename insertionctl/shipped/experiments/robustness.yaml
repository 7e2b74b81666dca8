# The paper's robustness study (Section V-D): the default network under conditions it never
# saw, against the same recipe trained on data with the condition.
# `insertionctl experiment robustness` (results: docs/results/robustness.md).
name: robustness
description: >
  Robustness of the Delta and Relation policies on square_peg. The network trained on plain data is
  evaluated under lighting, obstacles, grasp angle and a moving board; for the first three,
  the same recipe also collects and trains with the condition in its data and is evaluated
  under it. 50 fresh-grasp trials per row.
paper: >
  Delta inserts 50/50 under each condition with the matching data (grasp angle: data at 0
  and +-15 deg, tests up to +-45 deg); Relation needed extra data for obstacles.
tasks: [square_peg]
recipe: default
seeds: [0]
edits:
  # one grasp, point-sampled views: the collection its results page was made from (decisions/0027)
  collect: {supersample: 1, regrasp: false}
  eval: {policies: [delta, relation], trials: 50, record: 2}
arms:
  - {label: plain, conditions: [lighting, obstacles, grasp_yaw, board_motion]}
  # each evaluated under its own task file's condition, and without it: what the varied data cost
  - {label: lighting_data, task: "bench/tasks/lighting_data/{task}.yaml", conditions: [nominal]}
  - {label: obstacles_data, task: "bench/tasks/obstacles_data/{task}.yaml", conditions: [nominal]}
  # the obstacle data again: with today's default collection (decisions/0027), and with twice the iterations
  - {label: obstacles_data_default_collect, task: "bench/tasks/obstacles_data/{task}.yaml", conditions: [nominal],
     edits: {collect: {supersample: 2, regrasp: true}}}
  - {label: obstacles_data_double, task: "bench/tasks/obstacles_data/{task}.yaml", conditions: [nominal],
     edits: {collect: {iterations: 300}}}
  # today's collection again, with erase augmentation: a grey box on the images, like a distractor in view
  - {label: obstacles_data_erase, task: "bench/tasks/obstacles_data/{task}.yaml", conditions: [nominal],
     edits: {collect: {supersample: 2, regrasp: true}, train: {augment: {erase: 0.5}}}}
  - {label: grasp_data, task: "bench/tasks/grasp_yaw_data/{task}.yaml", conditions: [nominal]}
  # the same grasps with the targets where a turned-grasp trial starts, not about each grasp's own L_final
  - {label: grasp_data_nominal, task: "bench/tasks/grasp_yaw_nominal_data/{task}.yaml", conditions: [nominal]}
  # as many iterations over twice the span of grasp yaws (0, +-15, +-30 deg)
  - {label: grasp_data_wide, task: "bench/tasks/grasp_yaw_wide_data/{task}.yaml", conditions: [nominal]}
conditions:
  - {label: nominal, task: "{task}"}
  - {label: lighting, task: "bench/tasks/lighting/{task}.yaml"}
  - {label: obstacles, task: "bench/tasks/obstacles/{task}.yaml"}
  - {label: grasp_yaw, task: "bench/tasks/grasp_yaw/{task}.yaml"}
  - {label: board_motion, task: "bench/tasks/board_motion/{task}.yaml"}
small:
  trials: 5
  edits:
    train: {image_size: 32, batch_size: 16, steps: 40, eval_every: 20}
    collect: {image_size: 32, iterations: 10, unlabeled: 0}
    eval: {record: 0}
