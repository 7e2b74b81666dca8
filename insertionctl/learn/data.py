"""Training data: one or more collected datasets, split by iteration, normalised labels, and
batches as tensors.

Images are kept in memory up to `cache_mb`; a larger collection is read from the HDF5 file
per batch (sorted fancy indexing over 16-sample chunks), so memory stays bounded whatever the
dataset size. Held-out samples are whole iterations, never neighbouring frames of a training
iteration, which would leak their labels.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from insertionctl.collect.dataset import Dataset, open_dataset
from insertionctl.collect.targets import KINDS
from insertionctl.files import BadInput
from insertionctl.spec.fingerprint import content_hash

UNLABELED = KINDS.index("unlabeled")
# a std floor, so that an axis the data never varies (tilt with tilt0 = 0) is not blown up
STD_FLOOR = np.array([1e-4, 1e-4, 1e-4, 1e-3, 1e-3, 1e-3])


def dataset_fingerprint(ds: Dataset) -> str:
    a = ds.attrs
    return content_hash([a.get("spec_hash"), a.get("journal_json"), a.get("collection_json"), a.get("counts_json"),
                         int(ds.size)])


@dataclass
class Normalization:
    mean: np.ndarray  # (6,) m, rad
    std: np.ndarray  # (6,)

    def to_dict(self) -> dict:
        return {"mean": self.mean.tolist(), "std": self.std.tolist()}

    @staticmethod
    def from_dict(d: dict) -> "Normalization":
        return Normalization(np.asarray(d["mean"], dtype=np.float64), np.asarray(d["std"], dtype=np.float64))

    def normalise(self, label: np.ndarray) -> np.ndarray:
        return (label - self.mean) / self.std

    def denormalise(self, value: np.ndarray) -> np.ndarray:
        return value * self.std + self.mean


class _Images:
    """Both cameras of one dataset: in memory when they fit the cache budget, else on disk."""

    def __init__(self, ds: Dataset, budget_bytes: int):
        import h5py

        self.path = ds.path
        with h5py.File(ds.path, "r") as f:
            shape = f["samples"]["left"].shape
            self.bytes = 2 * int(np.prod(shape))
            self.in_memory = self.bytes <= budget_bytes
            if self.in_memory:
                self.left, self.right = f["samples"]["left"][...], f["samples"]["right"][...]
        self._file = None

    def take(self, rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if self.in_memory:
            return self.left[rows], self.right[rows]
        import h5py

        if self._file is None:
            self._file = h5py.File(self.path, "r")
        order = np.argsort(rows)
        unique, inverse = np.unique(rows[order], return_inverse=True)
        g = self._file["samples"]
        left, right = g["left"][unique], g["right"][unique]
        back = np.empty_like(order)
        back[order] = np.arange(len(order))
        return left[inverse][back], right[inverse][back]


def stack_images(left: np.ndarray, right: np.ndarray) -> torch.Tensor:
    """(B, H, W, 3) uint8 pairs -> (B, 6, H, W) float in [0, 1], left RGB then right RGB."""
    x = np.concatenate([left, right], axis=-1)
    return torch.from_numpy(x).permute(0, 3, 1, 2).float().div_(255.0)


@dataclass
class Batch:
    images: torch.Tensor  # (B, 6, H, W)
    wrench: torch.Tensor  # (B, 6) N, N m
    label: torch.Tensor  # (B, 6) normalised; NaN rows for unlabeled samples
    labeled: torch.Tensor  # (B,) bool
    task: torch.Tensor  # (B,) int


class TrainingData:
    """Rows of every dataset, addressed as (dataset index, row)."""

    def __init__(self, paths: list[Path], val_fraction: float, seed: int, cache_mb: int = 2048):
        self.datasets = [open_dataset(p) for p in paths]
        budget = cache_mb * 1024 * 1024
        self.images = []
        for ds in self.datasets:
            imgs = _Images(ds, budget)
            budget -= imgs.bytes if imgs.in_memory else 0
            self.images.append(imgs)
        self.tasks = [ds.attrs["task"] for ds in self.datasets]
        self.labels, self.kinds, self.wrench, self.iteration = [], [], [], []
        for ds in self.datasets:
            self.labels.append(ds.column("label"))
            self.kinds.append(ds.column("kind"))
            self.wrench.append(np.concatenate([ds.column("force"), ds.column("moment")], axis=1).astype(np.float32))
            self.iteration.append(ds.column("iteration"))
        self.goals = [ds.goal() for ds in self.datasets]
        rng = np.random.default_rng(seed)
        train, val, unlabeled = [], [], []
        for d, (kind, it) in enumerate(zip(self.kinds, self.iteration)):
            labeled = kind != UNLABELED
            iters = np.unique(it[labeled])
            n_val = int(round(val_fraction * len(iters)))
            held = set(rng.choice(iters, size=n_val, replace=False).tolist()) if n_val else set()
            is_val = labeled & np.isin(it, list(held))
            rows = np.arange(len(kind))
            train += [(d, r) for r in rows[labeled & ~is_val]]
            val += [(d, r) for r in rows[is_val]]
            unlabeled += [(d, r) for r in rows[~labeled]]
        self.train = np.array(train, dtype=np.int64).reshape(-1, 2)
        self.val = np.array(val, dtype=np.int64).reshape(-1, 2)
        self.unlabeled = np.array(unlabeled, dtype=np.int64).reshape(-1, 2)
        if len(self.train) < 2:
            raise BadInput(f"{paths[0]}: fewer than 2 labeled training samples; collect more iterations")
        all_train = np.stack([self.labels[d][r] for d, r in self.train])
        self.norm = Normalization(all_train.mean(axis=0), np.maximum(all_train.std(axis=0), STD_FLOOR))
        self.fingerprints = [dataset_fingerprint(ds) for ds in self.datasets]

    @property
    def image_size(self) -> int:
        return int(self.images[0].take(np.array([0]))[0].shape[1])

    def batch(self, rows: np.ndarray) -> Batch:
        """Rows (k, 2) of (dataset, row) -> tensors, in the given order."""
        n = len(rows)
        left = right = None
        wrench = np.empty((n, 6), np.float32)
        label = np.full((n, 6), np.nan)
        labeled = np.zeros(n, bool)
        for d in np.unique(rows[:, 0]):
            sel = np.nonzero(rows[:, 0] == d)[0]
            r = rows[sel, 1]
            lft, rgt = self.images[d].take(r)
            if left is None:
                left = np.empty((n,) + lft.shape[1:], np.uint8)
                right = np.empty_like(left)
            left[sel], right[sel] = lft, rgt
            wrench[sel] = self.wrench[d][r]
            lab = self.labels[d][r]
            label[sel] = self.norm.normalise(lab)
            labeled[sel] = self.kinds[d][r] != UNLABELED
        return Batch(stack_images(left, right), torch.from_numpy(wrench), torch.from_numpy(label).float(),
                     torch.from_numpy(labeled), torch.from_numpy(rows[:, 0].copy()))

    def goal_batch(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Goal images (T, 6, H, W), wrench (T, 6) and normalised goal labels (T, 6) per dataset."""
        g = [goal if goal is not None else None for goal in self.goals]
        if any(x is None for x in g):
            missing = [str(ds.path) for ds, x in zip(self.datasets, g) if x is None]
            raise BadInput(f"{missing[0]}: dataset has no /goal observation; collect it again")
        images = stack_images(np.concatenate([x["left"] for x in g]), np.concatenate([x["right"] for x in g]))
        wrench = torch.from_numpy(np.concatenate([np.concatenate([x["force"], x["moment"]], 1) for x in g]).astype(np.float32))
        label = torch.from_numpy(self.norm.normalise(np.concatenate([x["label"] for x in g]))).float()
        return images, wrench, label
