"""A training stage as one Ray task, on whichever node has the CPUs (and GPU) it declares.

The task gets the datasets (and a checkpoint to resume or fine-tune from) as bytes, trains in
a scratch folder on its node and returns the folder's files; the driver writes them into the
stage folder. So the checkpoint is the one a local run would leave, paths included, and no
node needs the driver's files.
"""

from __future__ import annotations

import dataclasses
import shutil
import tempfile
from pathlib import Path

import ray

from insertionctl.executor import Executor
from insertionctl.executor.ray_cluster import CANCEL, connect, unwrap
from insertionctl.files import LOCK_NAME, artifact_file, folder_lock, write_atomic

SKIP = (LOCK_NAME, "stage.started.json")  # the driver's own files in the stage folder


def resources(executor: Executor, threads: int, device: str) -> tuple[int, int]:
    """(CPUs, GPUs) a training asks for: its threads (0: a whole node, as locally all cores),
    and a GPU for cuda (auto: where the cluster has one)."""
    nodes = [n["Resources"] for n in ray.nodes() if n.get("Alive")]
    cpus = threads or max(int(r.get("CPU", 1)) for r in nodes)
    has_gpu = any(r.get("GPU", 0) >= 1 for r in nodes)
    return max(1, cpus), int(device == "cuda" or (device == "auto" and has_gpu))


def _folder_files(folder: Path) -> dict[str, bytes]:
    if not folder.is_dir():
        return {}
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name not in SKIP and not p.name.startswith(".")}


@ray.remote(max_retries=0)
def _train(config, datasets: list[tuple[str, bytes]], init: tuple[str, str, bytes] | None, resume: dict[str, bytes],
           progress):
    from insertionctl.learn.trainer import prepare_training

    root = Path(tempfile.mkdtemp(prefix="insertionctl-train-"))
    try:
        paths, aliases = [], []
        for i, (recorded, data) in enumerate(datasets):
            path = root / f"data{i}" / Path(recorded).name
            path.parent.mkdir(parents=True)
            path.write_bytes(data)
            paths.append(path)
            aliases.append((str(path), recorded))
        init_path = None
        if init is not None:
            recorded, name, data = init
            (root / "init").mkdir()
            (root / "init" / name).write_bytes(data)
            init_path = root / "init" if Path(recorded).name != name else root / "init" / name
            aliases.append((str(init_path), recorded))
        out = root / "train"
        out.mkdir()
        for name, data in resume.items():
            (out / name).parent.mkdir(parents=True, exist_ok=True)
            (out / name).write_bytes(data)
        trainer = prepare_training(dataclasses.replace(config, datasets=tuple(paths), out=out, init=init_path,
                                                       aliases=tuple(aliases)))
        result = trainer.fit(progress.put_nowait)
        return _folder_files(out), result.validation
    finally:
        shutil.rmtree(root, ignore_errors=True)


def train_on_cluster(executor: Executor, config, on_step=None) -> dict:
    """Run `config` (a `trainer.TrainConfig`) as a Ray task and write what it made into
    `config.out`; returns the validation errors. `on_step(row)` as the task reports its steps
    (the trainer's rows: step and losses). Interrupted, the task is stopped and keeps nothing."""
    with folder_lock(Path(config.out)):  # as a local training holds it: one writer per folder
        return _train_on_cluster(executor, config, on_step)


def _train_on_cluster(executor: Executor, config, on_step) -> dict:
    from ray.util.queue import Empty, Queue

    connect(executor)
    recipe = config.recipe
    t = recipe.train
    cpus, gpus = resources(executor, t.threads, config.device or t.device)
    # the task's torch uses the CPUs it was given (threads are how, not what: no stage key holds them)
    recipe = dataclasses.replace(recipe, train=dataclasses.replace(t, threads=cpus))
    datasets = [(str(p), artifact_file(Path(p), "dataset.h5").read_bytes()) for p in config.datasets]
    init = None
    if config.init is not None:
        file = artifact_file(Path(config.init), "checkpoint.pt")
        init = (str(config.init), file.name, file.read_bytes())
    out = Path(config.out)
    resume = {} if config.restart else _folder_files(out)
    progress = Queue(actor_options={"num_cpus": 0})
    ref = _train.options(num_cpus=cpus, num_gpus=gpus).remote(dataclasses.replace(config, recipe=recipe), datasets, init,
                                                              resume, progress)
    try:
        while True:
            if CANCEL.is_set():
                raise KeyboardInterrupt
            ready, _ = ray.wait([ref], timeout=0.5)
            try:
                for row in progress.get_nowait_batch(progress.qsize()):
                    if on_step is not None:
                        on_step(row)
            except Empty:
                pass
            if ready:
                break
        try:
            files, validation = ray.get(ref)
        except ray.exceptions.RayTaskError as exc:
            raise unwrap(exc) from None
    except BaseException:
        ray.cancel(ref, force=True)
        raise
    finally:
        ray.kill(progress.actor)
    for name, data in files.items():
        write_atomic(out / name, data)
    return validation
