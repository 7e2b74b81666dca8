"""`dataset export --format lerobot`: the LeRobot v3.0 files, read back with pyarrow, hold the
HDF5 dataset sample for sample."""

from __future__ import annotations

import io
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pa = pytest.importorskip("pyarrow")
pq = pytest.importorskip("pyarrow.parquet")

from insertionctl.collect.dataset import open_dataset  # noqa: E402
from insertionctl.collect.lerobot import episodes_of  # noqa: E402
from insertionctl.collect.targets import KINDS  # noqa: E402

CLI = [sys.executable, "-m", "insertionctl"]


@pytest.fixture(scope="module")
def tiny_dataset(tmp_path_factory) -> Path:
    """A real square_peg collection: 4 iterations and 6 unlabeled samples at 32 px."""
    from insertionctl.backend import SimConfig
    from insertionctl.collect.runner import CollectSettings, collect
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.spec import load_task, resolve_task

    out = tmp_path_factory.mktemp("tiny_collect")
    settings = CollectSettings(4, 6, seed=3, workers=1, cell=SimConfig(cameras=CameraConfig(size=32)))
    return collect(load_task(resolve_task("square_peg")), out, settings).path


@pytest.fixture(scope="module")
def exported(tiny_dataset, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("export") / "lerobot"
    r = subprocess.run(CLI + ["dataset", "export", str(tiny_dataset), "--format", "lerobot", "--out", str(out)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert f"wrote {out}" in r.stdout
    return out


def _frames(root: Path, info: dict, episodes: list[dict]):
    """Every data file the episodes point to, in order, as one table."""
    files = sorted({(e["data/chunk_index"], e["data/file_index"]) for e in episodes})
    return pa.concat_tables([pq.read_table(root / info["data_path"].format(chunk_index=c, file_index=f))
                             for c, f in files])


def _png(cell) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(cell["bytes"])))


def test_export_round_trips_every_sample(tiny_dataset, exported):
    ds = open_dataset(tiny_dataset)
    info = json.loads((exported / "meta" / "info.json").read_text())
    episodes = pq.read_table(exported / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()
    table = _frames(exported, info, episodes)
    assert info["codebase_version"] == "v3.0"
    assert (info["total_frames"], info["total_episodes"], table.num_rows) == (ds.size, len(episodes), ds.size)
    assert set(table.column_names) == set(info["features"])
    rows = table.to_pydict()
    assert rows["index"] == list(range(ds.size))
    for feature, column in (("observation.images.left", "left"), ("observation.images.right", "right")):
        images = ds.column(column)
        assert list(info["features"][feature]["shape"]) == list(images.shape[1:])
        for i, cell in enumerate(rows[feature]):
            assert np.array_equal(_png(cell), images[i]), f"{feature} row {i}"
    for feature, column in (("observation.force", "force"), ("observation.moment", "moment"),
                            ("observation.pose", "pose"), ("action", "label")):
        got = np.array(rows[feature], dtype=ds.column(column).dtype)
        assert np.array_equal(got, ds.column(column), equal_nan=True), feature
        assert info["features"][feature]["shape"] == [got.shape[1]]
    for feature in ("kind", "iteration", "time", "grip_drift"):
        assert np.array_equal(np.array(rows[feature]), ds.column(feature).astype(np.array(rows[feature]).dtype)), feature
    assert np.array_equal(np.array(rows["timestamp"], dtype=np.float32), ds.column("time").astype(np.float32))
    # unlabeled samples carry no action; labeled ones all do
    unlabeled = ds.column("kind") == KINDS.index("unlabeled")
    assert unlabeled.any() and np.isnan(ds.column("label")[unlabeled]).all()
    assert np.isfinite(np.array(rows["action"])[~unlabeled]).all()


def test_one_episode_per_iteration_with_its_own_frame_count(tiny_dataset, exported):
    ds = open_dataset(tiny_dataset)
    episodes = pq.read_table(exported / "meta" / "episodes" / "chunk-000" / "file-000.parquet").to_pylist()
    info = json.loads((exported / "meta" / "info.json").read_text())
    rows = _frames(exported, info, episodes).to_pydict()
    kind, iteration = ds.column("kind"), ds.column("iteration")
    # 4 labeled iterations and the unlabeled moves
    labeled = sorted(set(iteration[kind != KINDS.index("unlabeled")].tolist()))
    assert len(episodes) == len(labeled) + 1 == len(episodes_of(ds))
    start = 0
    for e in episodes:
        a, b = e["dataset_from_index"], e["dataset_to_index"]
        assert a == start and b - a == e["length"] > 0
        assert rows["episode_index"][a:b] == [e["episode_index"]] * e["length"]
        assert rows["frame_index"][a:b] == list(range(e["length"]))
        assert len(set(iteration[a:b].tolist())) == 1 and len(set((kind[a:b] == 2).tolist())) == 1
        start = b
    assert start == ds.size
    assert info["splits"] == {"train": f"0:{len(episodes)}"}


def test_stats_and_tasks_are_what_lerobot_reads(tiny_dataset, exported):
    ds = open_dataset(tiny_dataset)
    stats = json.loads((exported / "meta" / "stats.json").read_text())
    labels = ds.column("label")
    assert np.allclose(stats["action"]["mean"], np.nanmean(labels, axis=0))
    assert stats["action"]["count"] == [int(np.isfinite(labels).all(axis=1).sum())]
    assert np.allclose(stats["observation.force"]["max"], ds.column("force").max(axis=0))
    left = ds.column("left").astype(np.float64) / 255.0
    assert np.array(stats["observation.images.left"]["mean"]).shape == (3, 1, 1)
    assert np.allclose(np.array(stats["observation.images.left"]["mean"]).ravel(), left.reshape(-1, 3).mean(axis=0))
    tasks = pq.read_table(exported / "meta" / "tasks.parquet")
    assert tasks.column("task_index").to_pylist() == [0]
    assert tasks.column("task").to_pylist()[0].startswith("Insert a 12 mm square peg")
    # pandas (LeRobot's reader) takes `task` as the index
    assert json.loads(tasks.schema.metadata[b"pandas"])["index_columns"] == ["task"]


def test_export_refuses_a_folder_in_use_and_keeps_it(tiny_dataset, tmp_path):
    out = tmp_path / "busy"
    out.mkdir()
    (out / "mine.txt").write_text("keep me")
    r = subprocess.run(CLI + ["dataset", "export", str(tiny_dataset), "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == f"{out}: --out exists and is not an empty folder; nothing was written"
    assert [p.name for p in out.iterdir()] == ["mine.txt"] and (out / "mine.txt").read_text() == "keep me"
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".busy.")]  # no temporary folder left


def test_export_without_pyarrow_says_how_to_install(tiny_dataset, tmp_path):
    code = ("import sys; sys.modules['pyarrow'] = None; sys.modules['pyarrow.parquet'] = None; "
            "from insertionctl.cli import app; sys.argv = ['insertionctl'] + sys.argv[1:]; app()")
    r = subprocess.run([sys.executable, "-c", code, "dataset", "export", str(tiny_dataset), "--out", str(tmp_path / "x")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip() == "--format lerobot needs pyarrow: pip install -c constraints.txt -e '.[lerobot]'"
    assert not (tmp_path / "x").exists()
