"""The dataset file: HDF5, one row per sample in flat, chunked, gzip-compressed columns.

Layout (readable with h5py alone, see docs/data-formats.md):
    /samples/left, /samples/right   (N, H, W, 3) uint8   wrist camera images
    /samples/force                  (N, 3) float32       N, TCP frame, contact only (tared)
    /samples/moment                 (N, 3) float32       N m, about the TCP, TCP frame
    /samples/pose                   (N, 7) float64       TCP x y z (m), quaternion x y z w, world
    /samples/label                  (N, 6) float64       L_final - E (m, rad); NaN if unlabeled
    /samples/kind                   (N,) uint8           index into attrs kind_names
    /samples/iteration              (N,) int32           iteration (or unlabeled move) index
    /samples/time                   (N,) float64         s since the iteration's reset
    /samples/grip_drift             (N,) float32         m the plug has slipped in the fingers
    /goal/...                       (1, ...)             the same columns at L_final (plug inserted):
                                                         the Relation policy's goal observation
    root attrs                      format, task, spec_hash, spec_json, collection_json, seed,
                                    cameras_json, versions_json, complete, counts_json, ...
Rows are ordered by family (labeled first), iteration, then time, whatever the worker count.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from typing import TYPE_CHECKING

from insertionctl.errors import InsertionctlError
from insertionctl.collect.targets import KINDS
from insertionctl.files import artifact_file

if TYPE_CHECKING:  # the simulator is not needed to read a dataset
    from insertionctl.collect.episode import IterationRecord

FORMAT = "insertionctl-dataset"
FORMAT_VERSION = 1
COLUMNS = ("left", "right", "force", "moment", "pose", "label", "kind", "iteration", "time", "grip_drift")
UNITS = {"force": "N", "moment": "N m", "pose": "m, quaternion xyzw", "label": "m m m rad rad rad", "time": "s",
         "grip_drift": "m", "left": "RGB", "right": "RGB"}
IMAGE_CHUNK = 16  # samples per image chunk: small enough for random access while training


class DatasetError(InsertionctlError):
    """A file that is not a usable insertionctl dataset; the message names the file and why."""


def write_dataset(path: Path, records: list["IterationRecord"], attrs: dict, goal: "IterationRecord | None" = None) -> None:
    """Write all `records` (already in row order) to `path` atomically; `goal`, the final
    state's record, goes to the `/goal` group with the same columns."""
    import h5py

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    filled = [r for r in records if r.size]
    n = sum(r.size for r in filled)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["kind_names"] = list(KINDS)
            for k, v in attrs.items():
                f.attrs[k] = v
            g = f.create_group("samples")
            if filled:
                first = filled[0].columns
                for name in COLUMNS:
                    col = first[name]
                    chunks = (min(IMAGE_CHUNK, n),) + col.shape[1:] if col.ndim == 4 else None
                    ds = g.create_dataset(name, shape=(n,) + col.shape[1:], dtype=col.dtype, chunks=chunks or True,
                                          compression="gzip", compression_opts=4, shuffle=True)
                    if name in UNITS:
                        ds.attrs["units"] = UNITS[name]
                row = 0
                for r in filled:
                    for name in COLUMNS:
                        g[name][row:row + r.size] = r.columns[name]
                    row += r.size
            if goal is not None and goal.size:
                gg = f.create_group("goal")
                for name in COLUMNS:
                    gg.create_dataset(name, data=goal.columns[name])
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# root attributes the readers (dataset info, training, resume) cannot do without
REQUIRED_ATTRS = ("task", "seed", "spec_hash", "cameras_json", "collection_json", "counts_json", "unstable_json")


@dataclass
class Dataset:
    """An opened dataset file: root attributes parsed, columns read on demand. A column that
    cannot be read back (a damaged compressed chunk) raises DatasetError naming it."""

    path: Path
    attrs: dict
    size: int

    @contextlib.contextmanager
    def _reading(self, what: str):
        """h5py's OSError while reading `what` (a chunk that does not decompress, a truncated
        file) as a one-line DatasetError. A KeyError stays one: open_dataset has checked that
        every column is there, so asking for another is a bug."""
        import h5py

        try:
            with h5py.File(self.path, "r") as f:
                yield f
        except OSError as exc:
            raise DatasetError(f"{self.path}: {what} cannot be read, the file is damaged "
                               f"({' '.join(str(exc).split())}); collect it again") from None

    def column(self, name: str) -> np.ndarray:
        if not self.size:
            return np.zeros((0,))
        with self._reading(f"/samples/{name}") as f:
            return f["samples"][name][...]

    def rows(self, name: str, picks: np.ndarray) -> np.ndarray:
        """Rows `picks` (sorted, unique) of one column."""
        with self._reading(f"/samples/{name}") as f:
            return f["samples"][name][picks]

    def goal(self) -> dict[str, np.ndarray] | None:
        """The final-state record (`/goal`), or None for a dataset without one."""
        with self._reading("/goal") as f:
            return {k: v[...] for k, v in f["goal"].items()} if "goal" in f else None

    def verify(self) -> None:
        """Read every chunk of every column once (decompressing it), so a damaged file is
        refused up front rather than partway through a run; DatasetError names the column."""
        for group in ("samples", "goal"):
            with self._reading(f"/{group}") as f:
                names = list(f[group]) if group in f else []
            for name in names:
                with self._reading(f"/{group}/{name}") as f:
                    ds = f[group][name]
                    for sl in (ds.iter_chunks() if ds.chunks and ds.size else [()]):
                        ds[sl]

    def json_attr(self, name: str):
        return json.loads(self.attrs[name])


def open_dataset(path: Path) -> Dataset:
    """Check that `path` is a dataset this package wrote; raise DatasetError with one line if not."""
    import h5py

    path = artifact_file(path, "dataset.h5")
    if not path.is_file():
        raise DatasetError(f"{path}: no such dataset file")
    try:
        with h5py.File(path, "r") as f:
            attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
            if attrs.get("format") != FORMAT:
                raise DatasetError(f"{path}: not an insertionctl dataset (HDF5 without format={FORMAT!r})")
            if int(attrs.get("format_version", -1)) != FORMAT_VERSION:
                raise DatasetError(f"{path}: dataset format version {attrs.get('format_version')} is not {FORMAT_VERSION}")
            g = f.get("samples")
            if g is None:
                raise DatasetError(f"{path}: no /samples group")
            sizes = {name: g[name].shape[0] for name in COLUMNS if name in g}
            if sizes and (set(sizes) != set(COLUMNS) or len(set(sizes.values())) != 1):
                raise DatasetError(f"{path}: columns missing or of unequal length: {sizes}")
            size = next(iter(sizes.values())) if sizes else 0
    except DatasetError:
        raise
    except (OSError, KeyError, ValueError) as exc:
        raise DatasetError(f"{path}: not a readable HDF5 dataset ({' '.join(str(exc).split())})") from None
    missing = [k for k in REQUIRED_ATTRS if k not in attrs]
    if missing:
        raise DatasetError(f"{path}: dataset lacks the root attribute {missing[0]!r}"
                           + (f" (and {len(missing) - 1} more)" if len(missing) > 1 else "") + "; collect it again")
    for k in (k for k in REQUIRED_ATTRS if k.endswith("_json")):
        try:
            json.loads(attrs[k])
        except (TypeError, ValueError) as exc:
            raise DatasetError(f"{path}: root attribute {k!r} is not JSON ({' '.join(str(exc).split())[:120]})") from None
    cams = json.loads(attrs["cameras_json"])
    if not isinstance(cams, dict) or not isinstance(cams.get("config"), dict) or \
            not isinstance(cams.get("intrinsics"), dict) or "width" not in cams["intrinsics"]:
        raise DatasetError(f"{path}: root attribute 'cameras_json' lacks the camera's config or intrinsics")
    return Dataset(path, attrs, size)
