"""A plain (non-editable) install carries the shipped tasks, recipes, cells and experiments: from
any folder, `insertionctl tasks` lists them, `run --task NAME` finds the task and the default
recipe, `cell list` the cells and `experiment` the experiments."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from insertionctl.spec import list_tasks

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def installed(tmp_path_factory) -> Path:
    """The package as `pip install .` lays it out (no dependencies: the test's own are used)."""
    target = tmp_path_factory.mktemp("site")
    r = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--no-build-isolation",
                        "--target", str(target), str(ROOT)], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    return target


def _cli(installed: Path, cwd: Path, *args: str) -> subprocess.CompletedProcess:
    # PYTHONPATH comes before the editable install of this checkout, so the copy is what runs
    env = {"PYTHONPATH": str(installed), "PATH": "/usr/bin:/bin"}
    return subprocess.run([sys.executable, "-m", "insertionctl", *args], capture_output=True, text=True, cwd=cwd,
                          env=env, timeout=300)


def test_an_installed_copy_lists_and_runs_the_shipped_tasks(installed, tmp_path):
    where = subprocess.run([sys.executable, "-c", "import insertionctl; print(insertionctl.__file__)"],
                           capture_output=True, text=True, env={"PYTHONPATH": str(installed)}, cwd=tmp_path)
    assert Path(where.stdout.strip()).is_relative_to(installed)
    listed = _cli(installed, tmp_path, "tasks")
    assert listed.returncode == 0, listed.stderr[-2000:]
    names = [line.split()[0] for line in listed.stdout.splitlines() if line.strip()]
    assert names == [p.stem for p in list_tasks()] and len(names) >= 6
    plan = _cli(installed, tmp_path, "run", "--task", "usb", "--dry-run")
    assert plan.returncode == 0, plan.stderr[-2000:]
    assert "recipe default" in plan.stdout and "collect" in plan.stdout
    assert list(tmp_path.iterdir()) == []  # a dry run writes nothing
    cells = _cli(installed, tmp_path, "cell", "list")
    assert cells.returncode == 0, cells.stderr[-2000:]
    assert [line.split()[0] for line in cells.stdout.splitlines()] == ["sim", "ur5e_example"]
    experiments = _cli(installed, tmp_path, "experiment")
    assert experiments.returncode == 0, experiments.stderr[-2000:]
    assert [line.split()[0] for line in experiments.stdout.splitlines()] == \
        sorted(p.stem for p in (ROOT / "experiments").glob("*.yaml"))
    assert list(tmp_path.iterdir()) == []
