"""Shared helpers for the spec tests: a small valid task document to break on purpose."""

from __future__ import annotations

from pathlib import Path

import pytest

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
