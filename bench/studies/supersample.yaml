# Anti-aliasing at no training cost: the benchmark recipe as it is, and with each 64 px image
# rendered at 2 x 2 points per pixel and averaged (collect.supersample 2). `insertionctl
# experiment bench/studies/supersample.yaml --out runs/studies/supersample --report
# docs/results/supersample`. The plain arm is the benchmark recipe as it was before
# decisions/0027 (one grasp, point-sampled views); the supersampled_regrasp arm is its
# collection since.
name: supersample
description: >
  Anti-aliased views at the network's own size. The benchmark's collection, training and 200
  Delta trials per task: as they are, and with every camera image rendered at twice its size
  and averaged down to 64 px (collect.supersample 2), the filter the zoom study's antialiased
  arm got from 128 px collections, at the plain arm's storage and training cost; and those
  views with each labeled iteration holding the plug in its own grasp (collection.regrasp).
paper: >
  The paper's cameras are RealSense D435s, whose pixels integrate light over their area; a
  point-sampled render does not.
tasks: [usb_c, hdmi, rj45, aux, dc12v, ac_2pin, bench/heldout/usb_b.yaml, bench/heldout/rect_plug.yaml]
recipe: benchmark
seeds: [0, 1]
edits:
  eval: {policies: [delta], trials: 200}
# every arm spells both settings out, so that its runs stay the same whatever the recipe's defaults
arms:
  - {label: plain, edits: {collect: {supersample: 1, regrasp: false}}}
  - {label: supersampled, edits: {collect: {supersample: 2, regrasp: false}}}
  # and a grasp per labeled iteration: with one grasp the plug's yaw in the image never varies,
  # so nothing makes the network read it, and a fresh grasp's yaw goes uncorrected
  - {label: supersampled_regrasp, edits: {collect: {supersample: 2, regrasp: true}}}
small:
  trials: 5
  edits:
    train: {image_size: 16, batch_size: 16, steps: 40, eval_every: 20}
    collect: {image_size: 32, iterations: 10, unlabeled: 0}
    eval: {record: 0}
