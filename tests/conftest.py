"""Shared helpers for the spec tests: a small valid task document to break on purpose."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# pytest-xdist's workers share the cores. Torch's OpenMP threads spin while they wait, so two
# workers each on every core stall each other; give each its share. Set before torch is
# imported, and inherited by the CLI subprocesses the tests start.
if os.environ.get("PYTEST_XDIST_WORKER_COUNT"):
    _share = max(1, (os.cpu_count() or 1) // int(os.environ["PYTEST_XDIST_WORKER_COUNT"]))
    os.environ.setdefault("OMP_NUM_THREADS", str(_share))

# How .ci/run's `--dist loadgroup` shares the tests between workers. Each module goes to one
# worker whole, so its module fixtures are built once. A module may name a group in
# `XDIST_GROUP` to share a worker with another: each worker builds its own session fixtures,
# so the modules that train the same network go together. A module with `XDIST_SPREAD_BY`
# (a fixture's name) instead sends each value of that fixture to a worker of its own.
def pytest_collection_modifyitems(config, items):
    for item in items:
        module = item.module
        group = getattr(module, "XDIST_GROUP", module.__name__)
        spread, callspec = getattr(module, "XDIST_SPREAD_BY", None), getattr(item, "callspec", None)
        if spread and callspec and spread in callspec.params:
            group = f"{group}[{callspec.params[spread]}]"
        item.add_marker(pytest.mark.xdist_group(group))


# A valid single-hole task; tests replace one snippet to break exactly one rule.
BASE = """\
name: t
description: A test task. Second sentence.
randomization: none
success: inserted
board:
  position_mm: [450, 0, 25]
  size_mm: [100, 100, 25]
socket:
  holes:
    - profile: {kind: rectangle, width_mm: 10, height_mm: 6}
      depth_mm: 12
plug:
  clearance_mm: 0.5
"""


def walk(data, loc=()):
    """(location, value) of every value of a parsed YAML document, containers included, e.g.
    (("socket", "holes", 0, "depth_mm"), 12)."""
    yield loc, data
    if isinstance(data, dict):
        for key, value in data.items():
            yield from walk(value, (*loc, key))
    elif isinstance(data, list):
        for i, value in enumerate(data):
            yield from walk(value, (*loc, i))


def line_of(text: str, needle: str) -> int:
    """1-based line of the only line containing `needle`."""
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if needle in line]
    assert len(hits) == 1, (needle, hits)
    return hits[0]


@pytest.fixture
def write_task(tmp_path: Path, monkeypatch: pytest.MonkeyPatch):
    """write_task(text, stem='t') -> path of a task file under tmp_path (also the cwd)."""
    monkeypatch.chdir(tmp_path)

    def write(text: str, stem: str = "t") -> Path:
        path = tmp_path / f"{stem}.yaml"
        path.write_text(text, encoding="utf-8")
        return path

    return write


@pytest.fixture(scope="module")
def torch_one_thread():
    """Torch on one thread for a module: two OpenMP threads on a 2-core machine stall badly
    whenever another process is busy; one keeps the network tests fast and steady."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


# ------------------------------------------------------------------ shared learning fixtures
SMALL_IMAGE = 32  # px: the learning tests' camera and network resolution


def small_recipe(**train):
    """The default recipe at the learning tests' size; `train` overrides its training fields."""
    import dataclasses

    from insertionctl.learn.recipe import load_recipe, resolve_recipe

    r = load_recipe(resolve_recipe("default"))
    base = dict(image_size=SMALL_IMAGE, batch_size=32, steps=4, eval_every=2, threads=0)
    return dataclasses.replace(r, train=dataclasses.replace(r.train, **{**base, **train}))


@pytest.fixture
def restore_torch_threads():
    """The trainer and the learned policy set torch's global thread count; put it back."""
    import torch

    before = torch.get_num_threads()
    yield
    torch.set_num_threads(before)


@pytest.fixture(scope="session")
def square_peg_dataset(tmp_path_factory) -> Path:
    """A real square_peg collection: 48 iterations of Algorithm 1 at 32 px, two workers."""
    from insertionctl.collect.runner import CollectSettings, collect
    from insertionctl.robot.camera_rig import CameraConfig
    from insertionctl.backend import SimConfig
    from insertionctl.spec import load_task, resolve_task

    out = tmp_path_factory.mktemp("square_peg_collect")
    spec = load_task(resolve_task("square_peg"))
    settings = CollectSettings(48, 30, seed=1, workers=2, cell=SimConfig(cameras=CameraConfig(size=SMALL_IMAGE)))
    return collect(spec, out, settings).path


@pytest.fixture(scope="session")
def trained_square_peg(square_peg_dataset, tmp_path_factory):
    """One small network trained on that collection (250 steps), shared by the tests that
    check it learned and the ones that run it in closed loop. Returns its TrainResult."""
    import torch

    from insertionctl.learn.trainer import Trainer

    before = torch.get_num_threads()
    out = tmp_path_factory.mktemp("square_peg_train")
    try:
        return Trainer(small_recipe(steps=250, eval_every=250, lr=1e-3), [square_peg_dataset], out).fit()
    finally:
        torch.set_num_threads(before)
