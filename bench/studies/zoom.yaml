# More pixels on the hole: the benchmark recipe as it is, and with a zoomed second view
# (train.zoom 2 on 128 px camera images). `insertionctl experiment bench/studies/zoom.yaml
# --out runs/studies/zoom --report docs/results/zoom`; the plain arm is the benchmark's own
# runs where runs/studies/zoom/plain links to runs/bench.
name: zoom
description: >
  A zoomed second view. The benchmark's collection, training and 200 Delta trials per task:
  as they are; with the network also given the central half of each camera image at the
  camera's own pixels (collect.image_size 128, train.zoom 2); and with the 128 px images
  alone, shrunk to the network's 64 px with anti-aliasing as the zoom arm's full views are.
paper: >
  The paper's cameras are RealSense D435s at their own resolution; it does not say what the
  network's input size is.
tasks: [usb_c, rj45, hdmi, aux, dc12v, bench/heldout/usb_b.yaml, bench/heldout/rect_plug.yaml]
recipe: benchmark
seeds: [0]
edits:
  # one grasp, point-sampled views: the collection its results page was made from (decisions/0027)
  collect: {supersample: 1, regrasp: false}
  eval: {policies: [delta], trials: 200}
arms:
  - {label: plain}
  - {label: zoom, edits: {train: {zoom: 2}, collect: {image_size: 128}}}
  # the zoom arm's full views are its 128 px images shrunk with anti-aliasing; this arm has
  # those views alone, so it tells the anti-aliasing's share from the zoomed centre's
  - {label: antialiased, edits: {collect: {image_size: 128}}}
small:
  trials: 5
  edits:
    train: {image_size: 16, batch_size: 16, steps: 40, eval_every: 20}
    collect: {image_size: 32, iterations: 10, unlabeled: 0}
    eval: {record: 0}
