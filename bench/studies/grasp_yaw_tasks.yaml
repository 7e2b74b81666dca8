# The robustness study's grasp-angle rows on tasks that a quarter turn does not map onto
# themselves: `insertionctl experiment bench/studies/grasp_yaw_tasks.yaml --out
# runs/studies/grasp_yaw_tasks --report docs/results/grasp_yaw_tasks`. square_peg's rows are
# experiments/robustness.yaml's, under the same edits.
name: grasp_yaw_tasks
description: >
  The plain network and the network trained on grasp-yaw data (0 and +-15 deg, targets about
  the nominal L_final), each under a grasp turned by up to +-45 deg, on ac_2pin (two blades)
  and usb (a rectangle), which a half turn maps onto themselves but a quarter turn does not.
  50 fresh-grasp trials per row.
paper: >
  Delta inserts 50/50 with grasp data at 0 and +-15 deg, tested up to +-45 deg.
tasks: [ac_2pin, usb]
recipe: default
seeds: [0]
edits:
  # the robustness study's collection and evaluation, so square_peg's rows compare
  collect: {supersample: 1, regrasp: false}
  eval: {policies: [delta, relation], trials: 50, record: 2}
arms:
  - {label: plain, conditions: [grasp_yaw]}
  - {label: grasp_data_nominal, task: "bench/tasks/grasp_yaw_nominal_data/{task}.yaml", conditions: [nominal]}
conditions:
  - {label: nominal, task: "{task}"}
  - {label: grasp_yaw, task: "bench/tasks/grasp_yaw/{task}.yaml"}
small:
  trials: 5
  edits:
    train: {image_size: 32, batch_size: 16, steps: 40, eval_every: 20}
    collect: {image_size: 32, iterations: 10, unlabeled: 0}
    eval: {record: 0}
