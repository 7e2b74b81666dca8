"""`dataset info` and `dataset show`: statistics and a contact sheet of a dataset file."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from insertionctl.collect.dataset import Dataset, DatasetError
from insertionctl.collect.targets import KINDS
from insertionctl.correction import AXES

# labels cross the boundary in mm and deg
_SCALE = np.array([1e3, 1e3, 1e3, np.rad2deg(1), np.rad2deg(1), np.rad2deg(1)])
_UNIT = ("mm", "mm", "mm", "deg", "deg", "deg")


def label_statistics(ds: Dataset) -> list[dict]:
    """Per axis over the labeled samples: mean, std, min, max, median |x| (mm / deg)."""
    label = ds.column("label") if ds.size else np.zeros((0, 6))
    label = label[~np.isnan(label).any(axis=1)] * _SCALE
    rows = []
    for i, axis in enumerate(AXES):
        col = label[:, i]
        stat = (lambda f: float(f(col)) if len(col) else float("nan"))
        rows.append({"axis": axis, "unit": _UNIT[i], "mean": stat(np.mean), "std": stat(np.std), "min": stat(np.min),
                     "max": stat(np.max), "median_abs": float(np.median(np.abs(col))) if len(col) else float("nan")})
    return rows


def info(ds: Dataset) -> dict:
    kinds = ds.column("kind") if ds.size else np.zeros(0, np.uint8)
    cams = ds.json_attr("cameras_json")
    return {
        "path": str(ds.path),
        "task": ds.attrs.get("task"),
        "spec_hash": ds.attrs.get("spec_hash"),
        "complete": bool(ds.attrs.get("complete")),
        "seed": int(ds.attrs.get("seed")),
        "samples": ds.size,
        "counts": {name: int(np.sum(kinds == i)) for i, name in enumerate(KINDS)},
        "iterations": ds.json_attr("collection_json").get("iterations"),
        "image_size_px": cams["intrinsics"]["width"],
        "unstable_iterations": len(ds.json_attr("unstable_json")),
        "discarded_samples": int(ds.attrs.get("discarded", 0)),
        "bytes": ds.path.stat().st_size,
        "bytes_per_sample": ds.path.stat().st_size / max(ds.size, 1),
        "labels": label_statistics(ds),
    }


def contact_sheet(ds: Dataset, out: Path, count: int = 16, columns: int = 4, seed: int = 0) -> Path:
    """A grid of stereo pairs (left | right) with their kind and label, as a PNG. The
    samples are read before anything is drawn or written: a damaged file writes nothing."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from insertionctl.files import write_figure

    if ds.size == 0:
        raise DatasetError(f"{ds.path}: the dataset has no samples to show")
    rng = np.random.default_rng(seed)
    picks = np.sort(rng.choice(ds.size, size=min(count, ds.size), replace=False))
    left, right, label, kind = (ds.rows(name, picks) for name in ("left", "right", "label", "kind"))
    rows = -(-len(picks) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(columns * 3.2, rows * 1.9), squeeze=False)
    for ax in axes.ravel():
        ax.axis("off")
    for ax, l, r, lab, k in zip(axes.ravel(), left, right, label, kind):
        ax.imshow(np.concatenate([l, r], axis=1), interpolation="nearest")
        if np.isnan(lab).any():
            text = f"{KINDS[k]}: no label"
        else:
            d = lab * _SCALE
            text = f"{KINDS[k]}: dx {d[0]:+.1f} dy {d[1]:+.1f} dz {d[2]:+.1f} mm\nrz {d[5]:+.1f} deg"
        ax.set_title(text, fontsize=7)
    fig.suptitle(f"{ds.attrs.get('task')}: {ds.size} samples, left | right wrist camera, label = L_final - E", fontsize=9)
    fig.tight_layout()
    return write_figure(Path(out), fig, dpi=110)
