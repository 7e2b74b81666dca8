"""train.calibrate applied to a network that was trained without it: the same weights, with
the heads' mean errors on its own un-augmented training images kept as offsets. Calibration
never changes the weights, so this is the network `train` makes with `calibrate: true`.
With --off, the reverse: a calibrated network without its offsets.

    PYTHONPATH=. python bench/calibrate.py RUN/train [--dataset RUN/collect/dataset.h5]
                                           [--recipe benchmark] [--off] --out FOLDER

Writes FOLDER/checkpoint.pt, policy.json and validation.md; evaluate it with
`insertionctl eval --task T --checkpoint FOLDER --trials 200 --out ...`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from insertionctl.learn.checkpoint import load_checkpoint  # noqa: E402
from insertionctl.learn.recipe import load_recipe, resolve_recipe  # noqa: E402
from insertionctl.learn.trainer import Trainer, write_reports  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("train", type=Path, help="a train folder holding checkpoint.pt")
    ap.add_argument("--dataset", type=Path, help="its collection (default: TRAIN/../collect/dataset.h5)")
    ap.add_argument("--recipe", default="benchmark", help="the recipe it was trained with")
    ap.add_argument("--off", action="store_true", help="write the network without offsets instead")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    recipe = load_recipe(resolve_recipe(a.recipe))
    ck = load_checkpoint(a.train / "checkpoint.pt")
    trained = ck["recipe"]["train"]
    # what decides the rows and the input: the network's own, whatever the named recipe says
    recipe = dataclasses.replace(recipe, train=dataclasses.replace(
        recipe.train, seed=trained["seed"], image_size=trained["image_size"], val_fraction=trained["val_fraction"],
        zoom=trained.get("zoom", 1.0), calibrate=not a.off))
    dataset = a.dataset or a.train.parent / "collect" / "dataset.h5"
    tr = Trainer(recipe, [dataset], a.out)
    if ck["normalization"] != tr.data.norm.to_dict():
        sys.exit(f"{dataset}: not the collection {a.train} was trained on (its label normalisation differs)")
    tr.model.load_state_dict(ck["model"])
    tr.step, tr.history = int(ck["step"]), json.loads(ck["history"])
    tr.calibrate_outputs()
    tr.validation = {**tr.evaluate(), "step": tr.step}
    tr.save()
    write_reports(tr.out, tr.history, tr.validation)
    before = json.loads(ck["validation"])["delta"]
    after = tr.validation["delta"]
    offset = tr.validation.get("delta_offset") or json.loads(ck["validation"]).get("delta_offset") or {}
    print("axis   before  after  offset (mm, deg)")
    for axis in ("x", "y", "z", "rz"):
        print(f"{axis:4s} {before[axis]:7.3f} {after[axis]:6.3f} {offset.get(axis, 0.0):+7.3f}")


if __name__ == "__main__":
    main()
