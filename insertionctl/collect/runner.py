"""Collect a dataset: plan the iterations, run the missing ones on the executor's workers
(local processes or a Ray cluster), write each as a shard, then assemble `dataset.h5` from
the shards.

Every iteration depends only on (seed, family, index), so the dataset is the same for any
worker count and a resumed run ends where an uninterrupted one would. The unit of loss on a
SIGKILL is the iteration being simulated; Ctrl-C assembles what is finished into a dataset
marked incomplete, and the next run resumes from the shards.
"""

from __future__ import annotations

import platform
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from insertionctl.backend import CellConfig, RealConfig, SimConfig, open_cell
from insertionctl.collect import shards
from insertionctl.collect.dataset import FORMAT_VERSION, DatasetError, open_dataset, write_dataset
from insertionctl.collect.episode import IterationRecord, run_iteration
from insertionctl.collect.targets import GOAL, KINDS, LABELED, UNLABELED, goal_plan, labeled_plan, unlabeled_iterations, unlabeled_plan
from insertionctl.executor import Executor, worker_pool
from insertionctl.files import BadInput, folder_lock
from insertionctl.layout import DATASET
from insertionctl.robot.camera_rig import camera_poses_in_tcp, intrinsics
from insertionctl.robot.interface import Cell
from insertionctl.spec.fingerprint import NOT_IN_SCENE, canonical_json, content_hash, spec_dict, spec_hash
from insertionctl.spec.task import TaskSpec


@dataclass(frozen=True)
class CollectSettings:
    iterations: int
    unlabeled: int  # samples
    seed: int = 0
    workers: int = 1  # local worker processes, where no `executor` is given
    cell: CellConfig = field(default_factory=SimConfig)  # the simulated cell, or a real one
    executor: Executor | None = None  # None: `workers` local processes

    def __post_init__(self):
        if self.executor is None:
            object.__setattr__(self, "executor", Executor("local", self.workers))


@dataclass
class CollectSummary:
    path: Path
    samples: int
    counts: dict
    unstable: int
    discarded: int
    ran: int  # iterations simulated by this call (the rest came from shards)
    seconds: float
    complete: bool


class CollectionInterrupted(Exception):
    def __init__(self, summary: CollectSummary):
        super().__init__("interrupted")
        self.summary = summary


def _journal_settings(spec: TaskSpec, settings: CollectSettings) -> dict:
    """What a shard depends on. Counts are left out, so a run with more iterations reuses
    the shards of a smaller one."""
    d = spec_dict(spec)
    for key in NOT_IN_SCENE:
        d.pop(key, None)
    d["collection"] = {k: v for k, v in d["collection"].items() if k not in ("iterations", "unlabeled")}
    return {"format_version": FORMAT_VERSION, "spec": content_hash(d), "seed": settings.seed,
            "sim": content_hash(asdict(settings.cell))}


def camera_description(cfg) -> dict:
    """Intrinsics (px) and each camera's pose in the TCP frame (4x4, OpenGL convention:
    the camera looks along its -z, image up is its +y)."""
    eyes, aim, up = camera_poses_in_tcp(cfg)
    extrinsics = {}
    for name, eye in zip(("left", "right"), eyes):
        z = (eye - aim) / np.linalg.norm(eye - aim)
        x = np.cross(up, z)
        x /= np.linalg.norm(x)
        m = np.eye(4)
        m[:3, 0], m[:3, 1], m[:3, 2], m[:3, 3] = x, np.cross(z, x), z, eye
        extrinsics[name] = m.tolist()
    return {"intrinsics": intrinsics(cfg), "camera_in_tcp": extrinsics, "config": asdict(cfg)}


def _versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for pkg in ("insertionctl", "numpy", "pybullet", "pin", "h5py"):
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = "unknown"
    return out


def _plans(spec: TaskSpec, final, settings: CollectSettings) -> list[tuple[int, int]]:
    jobs = [(LABELED, i) for i in range(settings.iterations)]
    jobs += [(UNLABELED, i) for i in range(unlabeled_iterations(spec, settings.unlabeled))]
    return jobs + [(GOAL, 0)]


def _plan(spec: TaskSpec, final, seed: int, family: int, index: int):
    return {LABELED: labeled_plan, UNLABELED: unlabeled_plan, GOAL: goal_plan}[family](spec, final, seed, index)


# ------------------------------------------------------------------ workers
class _Collector:
    """A worker's state: its own cell, rebuilt after an unstable iteration."""

    def __init__(self, spec: TaskSpec, config: CellConfig, seed: int):
        self.spec, self.config, self.seed = spec, config, seed
        self.cell: Cell = open_cell(spec, config)
        self.fresh = True  # no iteration has run on this cell yet

    def renew(self) -> None:
        self.cell.close()
        self.cell = open_cell(self.spec, self.config)
        self.fresh = True

    def close(self) -> None:
        self.cell.close()


def _collect_job(worker: _Collector, job: tuple[int, int]) -> IterationRecord:
    """One iteration. One that blows up on a cell that has run others is run again on a fresh
    cell: the simulator keeps some contact state across resets, so a blow-up there may come
    from the history, which depends on how the iterations were spread over workers
    (docs/decisions/0004). Only an iteration unstable on a fresh cell is dropped."""
    plan = _plan(worker.cell.spec, worker.cell.final_pose, worker.seed, *job)
    record = run_iteration(worker.cell, plan)
    if record.unstable and not worker.fresh:
        worker.renew()
        record = run_iteration(worker.cell, plan)
    worker.fresh = False
    if record.unstable:  # start the next iteration from a fresh simulation
        worker.renew()
    return record


def _run_jobs(spec, settings, folder: Path, jobs, progress) -> None:
    """Simulate `jobs` on the executor's workers; the shards are written here, by the driver,
    as each iteration comes back (whichever worker, process or machine ran it)."""
    if not jobs:
        return
    with worker_pool(settings.executor, _Collector, (spec, settings.cell, settings.seed), len(jobs)) as pool:
        for record in pool.imap_unordered(_collect_job, jobs):
            shards.write_shard(folder, record)
            progress(record.family, record.index, record.size, record.unstable)


# ------------------------------------------------------------------ assembly
def _assemble(spec: TaskSpec, settings: CollectSettings, out: Path, folder: Path, jobs, complete: bool,
              ran: int, started: float) -> CollectSummary:
    records: list[IterationRecord] = []
    goal = None
    unstable, discarded = [], 0
    left = settings.unlabeled
    for family, index in jobs:
        if not shards.done(folder, family, index):
            continue
        r = shards.read_shard(shards.shard_path(folder, family, index))
        if r.unstable:
            unstable.append({"family": family, "index": index, "reason": r.unstable})
            discarded += r.discarded
            continue
        if family == GOAL:
            goal = r
            continue
        if family == UNLABELED:  # exactly `unlabeled` samples: the last move is cut short
            keep = max(0, min(r.size, left))
            left -= keep
            r.columns = {k: v[:keep] for k, v in r.columns.items()}
        records.append(r)
    kinds = np.concatenate([r.columns["kind"] for r in records]) if records else np.zeros(0, np.uint8)
    counts = {name: int(np.sum(kinds == i)) for i, name in enumerate(KINDS[:3])}
    collection = asdict(spec.collection) | {"iterations": settings.iterations, "unlabeled": settings.unlabeled}
    attrs = {
        "task": spec.name,
        "spec_hash": spec_hash(spec),
        "spec_json": canonical_json(spec_dict(spec)),
        "journal_json": canonical_json(_journal_settings(spec, settings)),
        "collection_json": canonical_json(collection),
        "seed": settings.seed,
        "cameras_json": canonical_json(camera_description(settings.cell.cameras)),
        "final_pose_json": canonical_json({"position": list(spec.final_pose.position),
                                           "quaternion_xyzw": list(spec.final_pose.quaternion)}),
        "sim_json": canonical_json(asdict(settings.cell)),
        "versions_json": canonical_json(_versions()),
        "counts_json": canonical_json(counts),
        "unstable_json": canonical_json(unstable),
        "discarded": discarded,
        "complete": bool(complete),
        # no creation time: the same command and seed give the same bytes (the file system dates it)
    }
    path = out / DATASET
    write_dataset(path, records, attrs, goal)
    return CollectSummary(path, int(len(kinds)), counts, len(unstable), discarded, ran, time.time() - started, complete)


def _up_to_date(out: Path, spec: TaskSpec, settings: CollectSettings) -> bool:
    try:
        ds = open_dataset(out / DATASET)
    except DatasetError:
        return False
    c = ds.json_attr("collection_json")
    return (bool(ds.attrs.get("complete")) and ds.attrs.get("journal_json") == canonical_json(_journal_settings(spec, settings))
            and c.get("iterations") == settings.iterations and c.get("unlabeled") == settings.unlabeled)


def collect(spec: TaskSpec, out: Path, settings: CollectSettings, on_progress=None, on_start=None) -> CollectSummary:
    """Collect into `out/dataset.h5`, journaling in `out/shards/`. `on_start(todo, total)` is
    called once, `on_progress(family, index, size, unstable)` after each simulated iteration.
    Raises `shards.ShardError` for a folder made with other settings, `CollectionInterrupted`
    (holding the summary of the partial dataset it wrote) on Ctrl-C, `files.FolderBusy` while
    another process collects into `out`; `files.BadInput` for several workers on a real cell."""
    if isinstance(settings.cell, RealConfig):
        if settings.executor.is_ray:
            raise BadInput("--executor ray: a real cell has one arm, so it collects here, with one worker")
        if (settings.executor.workers or 1) > 1:
            raise BadInput(f"--workers: a real cell has one arm, so it collects with one worker "
                           f"(got {settings.executor.workers})")
    with folder_lock(Path(out)):
        return _collect(spec, Path(out), settings, on_progress, on_start)


def _collect(spec: TaskSpec, out: Path, settings: CollectSettings, on_progress, on_start) -> CollectSummary:
    started = time.time()
    folder = out / "shards"
    folder.mkdir(parents=True, exist_ok=True)
    shards.check_manifest(folder, _journal_settings(spec, settings))
    jobs = _plans(spec, spec.final_pose, settings)
    if _up_to_date(out, spec, settings):
        ds = open_dataset(out / DATASET)
        return CollectSummary(ds.path, ds.size, ds.json_attr("counts_json"), len(ds.json_attr("unstable_json")),
                              int(ds.attrs["discarded"]), 0, time.time() - started, True)
    todo = [j for j in jobs if not shards.done(folder, *j)]
    if on_start is not None:
        on_start(len(todo), len(jobs))
    ran = 0

    def progress(family, index, size, unstable):
        nonlocal ran
        ran += 1
        if on_progress is not None:
            on_progress(family, index, size, unstable)

    try:
        _run_jobs(spec, settings, folder, todo, progress)
    except KeyboardInterrupt:
        raise CollectionInterrupted(_assemble(spec, settings, out, folder, jobs, False, ran, started)) from None
    return _assemble(spec, settings, out, folder, jobs, True, ran, started)
