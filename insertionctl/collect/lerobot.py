"""A collected dataset as a LeRobot v3.0 dataset (`insertionctl dataset export --format lerobot`).

Layout written under OUT:
    meta/info.json                          codebase_version v3.0, features, fps, paths
    meta/stats.json                         min, max, mean, std, count per feature
    meta/tasks.parquet                      the task's description, index `task`, column task_index
    meta/episodes/chunk-000/file-000.parquet   one row per episode: its rows and its data file
    meta/insertionctl.json                  provenance: task, spec hash, seed, units
    data/chunk-CCC/file-FFF.parquet         one row per sample, whole episodes per file

One episode per collection iteration: Algorithm 1's labeled iterations, then the unlabeled
moves, in the dataset's row order. The wrist images are PNG-encoded image features (lossless,
so the grey levels the network reads at sub-pixel precision survive), not video. `action` is
the label L_final - E (NaN for unlabeled samples), the correction a policy outputs.
"""

from __future__ import annotations

import io
import json
import shutil
import tempfile
from pathlib import Path

import numpy as np

from insertionctl.collect.dataset import Dataset
from insertionctl.collect.targets import KINDS
from insertionctl.errors import InsertionctlError

CODEBASE_VERSION = "v3.0"
CHUNKS_SIZE = 1000  # files per chunk folder, as LeRobot's writer
DATA_FILE_MB = 100  # a data file is closed once its images pass this size, as LeRobot's writer
DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
EPISODES_PATH = "meta/episodes/chunk-000/file-000.parquet"
IMAGES = {"observation.images.left": "left", "observation.images.right": "right"}
# exported name: (dataset column, dtype, per-axis names)
VECTORS = {
    "observation.force": ("force", "float32", ["fx", "fy", "fz"]),
    "observation.moment": ("moment", "float32", ["mx", "my", "mz"]),
    "observation.pose": ("pose", "float64", ["x", "y", "z", "qx", "qy", "qz", "qw"]),
    "action": ("label", "float64", ["x", "y", "z", "rx", "ry", "rz"]),
}
SCALARS = {"kind": ("kind", "int64"), "iteration": ("iteration", "int64"), "time": ("time", "float64"),
           "grip_drift": ("grip_drift", "float32")}
INDEX = {"timestamp": "float32", "frame_index": "int64", "episode_index": "int64", "index": "int64",
         "task_index": "int64"}
UNITS = {"observation.force": "N, TCP frame", "observation.moment": "N m, TCP frame",
         "observation.pose": "m, quaternion xyzw, world", "action": "m m m rad rad rad (L_final - E)",
         "time": "s since the iteration's reset", "grip_drift": "m", "kind": "index into kind_names"}


class ExportError(InsertionctlError):
    """An export that cannot be made; the message names the path and why."""


def _pyarrow():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise ExportError("--format lerobot needs pyarrow: pip install -c constraints.txt -e '.[lerobot]'") from None
    return pa, pq


def episodes_of(ds: Dataset) -> list[tuple[int, int]]:
    """(first row, end row) of each episode: runs of one iteration, labeled and unlabeled apart."""
    if not ds.size:
        return []
    key = np.stack([ds.column("kind") == KINDS.index("unlabeled"), ds.column("iteration")], axis=1)
    starts = np.r_[0, np.flatnonzero(np.any(key[1:] != key[:-1], axis=1)) + 1]
    return list(zip(starts.tolist(), np.r_[starts[1:], ds.size].tolist()))


def _png(image: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG", compress_level=6)
    return buf.getvalue()


def _fps(ds: Dataset, episodes) -> float | int:
    """Samples per second within an iteration (the median spacing of their times)."""
    t = ds.column("time")
    gaps = np.concatenate([np.diff(t[a:b]) for a, b in episodes]) if episodes else np.zeros(0)
    gaps = gaps[gaps > 0]
    if not len(gaps):
        return 1
    fps = 1.0 / float(np.median(gaps))
    return int(round(fps)) if abs(fps - round(fps)) < 1e-3 else fps


def _stats(values: np.ndarray, axis=0) -> dict:
    """LeRobot's per-feature statistics, ignoring NaN (the unlabeled samples' action)."""
    finite = np.isfinite(values)
    count = int(finite.all(axis=tuple(range(1, values.ndim))).sum()) if values.ndim > 1 else int(finite.sum())
    if not finite.any():
        nan = np.full(values.shape[1:], np.nan)
        return {"min": nan.tolist(), "max": nan.tolist(), "mean": nan.tolist(), "std": nan.tolist(), "count": [count]}
    return {"min": np.nanmin(values, axis=axis).tolist(), "max": np.nanmax(values, axis=axis).tolist(),
            "mean": np.nanmean(values, axis=axis).tolist(), "std": np.nanstd(values, axis=axis).tolist(),
            "count": [count]}


def _image_stats(ds: Dataset, column: str, chunk: int = 512) -> dict:
    """Per-channel statistics of an image column in [0, 1], shaped (3, 1, 1) as LeRobot's."""
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    total, total_sq, pixels = np.zeros(3), np.zeros(3), 0
    for start in range(0, ds.size, chunk):
        x = ds.rows(column, np.arange(start, min(ds.size, start + chunk))).reshape(-1, 3).astype(np.float64) / 255.0
        lo, hi = np.minimum(lo, x.min(axis=0)), np.maximum(hi, x.max(axis=0))
        total, total_sq, pixels = total + x.sum(axis=0), total_sq + (x * x).sum(axis=0), pixels + len(x)
    mean = total / max(pixels, 1)
    std = np.sqrt(np.maximum(total_sq / max(pixels, 1) - mean * mean, 0.0))
    shape = lambda v: v.reshape(3, 1, 1).tolist()  # noqa: E731
    return {"min": shape(lo), "max": shape(hi), "mean": shape(mean), "std": shape(std), "count": [ds.size]}


def _tasks_table(pa, task: str):
    """meta/tasks.parquet as pandas writes a frame indexed by `task` (LeRobot reads it with
    pandas), without needing pandas here."""
    pandas_meta = {
        "index_columns": ["task"], "column_indexes": [],
        "columns": [{"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64",
                     "metadata": None},
                    {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object",
                     "metadata": None}],
        "creator": {"library": "pyarrow", "version": pa.__version__}, "pandas_version": "2.2.0",
    }
    schema = pa.schema([("task_index", pa.int64()), ("task", pa.string())],
                       metadata={b"pandas": json.dumps(pandas_meta).encode()})
    return pa.table({"task_index": [0], "task": [task]}, schema=schema)


def export_lerobot(ds: Dataset, out: Path, progress=None) -> dict:
    """Write `ds` as a LeRobot v3.0 dataset in `out` (a new or empty folder), atomically:
    everything goes to a temporary folder beside it, renamed into place at the end."""
    pa, pq = _pyarrow()
    out = Path(out)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ExportError(f"{out}: --out exists and is not an empty folder; nothing was written")
    spec = ds.json_attr("spec_json") if "spec_json" in ds.attrs else {}
    task = " ".join(str(spec.get("description", "")).split()) or f"insert the {ds.attrs['task']} plug"
    episodes = episodes_of(ds)
    h, w = ds.rows("left", np.arange(1))[0].shape[:2] if ds.size else (0, 0)
    fps = _fps(ds, episodes)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        columns = {name: ds.column(col) for name, (col, _, _) in VECTORS.items()}
        columns.update({name: ds.column(col) for name, (col, _) in SCALARS.items()})
        rows, files, file_bytes, chunk_file = [], [], 0, [0, 0]
        table_parts: list[dict] = []

        def flush():
            nonlocal file_bytes
            if not table_parts:
                return
            path = tmp / DATA_PATH.format(chunk_index=chunk_file[0], file_index=chunk_file[1])
            path.parent.mkdir(parents=True, exist_ok=True)
            merged = {k: [v for part in table_parts for v in part[k]] for k in table_parts[0]}
            pq.write_table(_data_table(pa, merged, columns, [p["_rows"] for p in table_parts]), path)
            files.append(path)
            table_parts.clear()
            file_bytes = 0
            chunk_file[1] += 1
            if chunk_file[1] == CHUNKS_SIZE:
                chunk_file[0], chunk_file[1] = chunk_file[0] + 1, 0

        for e, (a, b) in enumerate(episodes):
            picks = np.arange(a, b)
            part = {"_rows": picks, "episode_index": [e] * (b - a), "frame_index": list(range(b - a))}
            for feature, col in IMAGES.items():
                part[feature] = [{"bytes": _png(img), "path": None} for img in ds.rows(col, picks)]
            size = sum(len(x["bytes"]) for f in IMAGES for x in part[f])
            if table_parts and file_bytes + size > DATA_FILE_MB * 2**20:
                flush()
            rows.append({"episode_index": e, "tasks": [task], "length": b - a,
                         "data/chunk_index": chunk_file[0], "data/file_index": chunk_file[1],
                         "dataset_from_index": a, "dataset_to_index": b,
                         "meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0})
            table_parts.append(part)
            file_bytes += size
            if progress is not None:
                progress(e, len(episodes))
        flush()
        episodes_path = tmp / EPISODES_PATH
        episodes_path.parent.mkdir(parents=True, exist_ok=True)
        pq.write_table(pa.Table.from_pylist(rows, schema=_episodes_schema(pa)), episodes_path)
        pq.write_table(_tasks_table(pa, task), tmp / "meta" / "tasks.parquet")
        features = _features(h, w)
        info = {"codebase_version": CODEBASE_VERSION, "robot_type": "ur5e", "total_episodes": len(episodes),
                "total_frames": ds.size, "total_tasks": 1, "chunks_size": CHUNKS_SIZE,
                "data_files_size_in_mb": DATA_FILE_MB, "video_files_size_in_mb": 200, "fps": fps,
                "splits": {"train": f"0:{len(episodes)}"}, "data_path": DATA_PATH, "video_path": None,
                "features": features}
        stats = {name: _stats(columns[name]) for name in VECTORS}
        stats.update({name: _stats(columns[name].astype(np.float64)) for name in SCALARS})
        stats.update({feature: _image_stats(ds, col) for feature, col in IMAGES.items()})
        _write_json(tmp / "meta" / "info.json", info)
        _write_json(tmp / "meta" / "stats.json", stats)
        _write_json(tmp / "meta" / "insertionctl.json", {
            "source": str(ds.path), "task": ds.attrs["task"], "spec_hash": ds.attrs["spec_hash"],
            "seed": int(ds.attrs["seed"]), "kind_names": list(KINDS), "units": UNITS})
        if out.exists():
            out.rmdir()
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return {"path": out, "episodes": len(episodes), "frames": ds.size, "files": len(files), "fps": fps}


def _data_table(pa, merged: dict, columns: dict, row_groups: list[np.ndarray]):
    picks = np.concatenate(row_groups)
    image = pa.struct([("bytes", pa.binary()), ("path", pa.string())])
    arrays = {feature: pa.array(merged[feature], type=image) for feature in IMAGES}
    for name, (_, dtype, axes) in VECTORS.items():
        values = np.ascontiguousarray(columns[name][picks], dtype=dtype)
        arrays[name] = pa.FixedSizeListArray.from_arrays(pa.array(values.reshape(-1)), len(axes))
    for name, (_, dtype) in SCALARS.items():
        arrays[name] = pa.array(columns[name][picks].astype(dtype))
    arrays["timestamp"] = pa.array(columns["time"][picks].astype(np.float32))
    arrays["frame_index"] = pa.array(np.asarray(merged["frame_index"], dtype=np.int64))
    arrays["episode_index"] = pa.array(np.asarray(merged["episode_index"], dtype=np.int64))
    arrays["index"] = pa.array(picks.astype(np.int64))
    arrays["task_index"] = pa.array(np.zeros(len(picks), dtype=np.int64))
    return pa.table(arrays)


def _episodes_schema(pa):
    ints = ("episode_index", "length", "data/chunk_index", "data/file_index", "dataset_from_index",
            "dataset_to_index", "meta/episodes/chunk_index", "meta/episodes/file_index")
    fields = [(name, pa.int64()) for name in ints]
    fields.insert(1, ("tasks", pa.list_(pa.string())))
    return pa.schema(fields)


def _features(h: int, w: int) -> dict:
    features = {feature: {"dtype": "image", "shape": [h, w, 3], "names": ["height", "width", "channel"]}
                for feature in IMAGES}
    features.update({name: {"dtype": dtype, "shape": [len(axes)], "names": axes}
                     for name, (_, dtype, axes) in VECTORS.items()})
    features.update({name: {"dtype": dtype, "shape": [1], "names": None} for name, (_, dtype) in SCALARS.items()})
    features.update({name: {"dtype": dtype, "shape": [1], "names": None} for name, dtype in INDEX.items()})
    return features


def _write_json(path: Path, obj) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(obj, indent=2, allow_nan=True) + "\n")
