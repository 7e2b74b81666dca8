"""A corpus of bad task files and recipes, through the real CLI in a fresh process: exit 2,
exactly one stderr line per problem naming the file (and line and field where there is one),
no traceback, and nothing written in the working directory."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import BASE

TASK = BASE.replace("name: t", "name: bad")  # the corpus files are all called bad.yaml


def _laughs(levels: int = 9) -> str:
    text = "lol0: &lol0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"
    for i in range(1, levels):
        text += f"lol{i}: &lol{i} [" + ", ".join([f"*lol{i - 1}"] * 9) + "]\n"
    return text


def _edit(old: str, new: str) -> str:
    assert old in TASK, old
    return TASK.replace(old, new)


# (case, "task" or "recipe", file text or None for a directory, expected (line, field, message)
# per stderr line; line and field None where the problem has none)
CORPUS = [
    # 1. non-finite and absurd numbers
    ("nan yaw", "task", _edit("  size_mm: [100, 100, 25]", "  size_mm: [100, 100, 25]\n  yaw_deg: .nan"),
     [(8, "board.yaw_deg", "must be a finite number (got .nan)")]),
    ("inf position", "task", _edit("[450, 0, 25]", "[.inf, 0, 25]"), [(6, "board.position_mm[0]", "must be a finite number (got .inf)")]),
    ("nan hole offset", "task", _edit("      depth_mm: 12", "      offset_mm: [.nan, 0]\n      depth_mm: 12"),
     [(11, "socket.holes[0].offset_mm[0]", "must be a finite number (got .nan)")]),
    ("huge board", "task", _edit("[100, 100, 25]", "[1e300, 100, 25]"), [(7, "board.size_mm[0]", "must be <= 5000 (got 1e+300)")]),
    ("heavy plug", "task", _edit("clearance_mm: 0.5", "clearance_mm: 0.5\n  mass_kg: 1e30"), [(14, "plug.mass_kg", "must be <= 10 (got 1e+30)")]),
    # 2. bounded loading, tasks and recipes
    ("billion laughs", "task", TASK + _laughs(), [(19, "lol5", "expands to more than 100000 values once aliases are expanded (limit 100000)")]),
    ("recursive alias", "task", TASK + "tags: &a [*a]\n", [(14, "tags[0]", "alias *a is inside the value it refers to (a recursive alias)")]),
    ("3000 brackets", "task", TASK + "tags: " + "[" * 3000 + "]" * 3000 + "\n", [(14, "tags[0][0]", "nested deeper than 64 levels")]),
    ("recipe laughs", "recipe", "name: r\n" + _laughs(), [(7, "lol5", "expands to more than 100000 values once aliases are expanded (limit 100000)")]),
    ("recipe recursive alias", "recipe", "name: r\ntasks: &a [*a]\n", [(2, "tasks[0]", "alias *a is inside the value it refers to (a recursive alias)")]),
    ("recipe 3000 brackets", "recipe", "name: r\ntasks: " + "[" * 3000 + "]" * 3000 + "\n", [(2, "tasks[0][0]", "nested deeper than 64 levels")]),
    # 3. recipes as strict as tasks
    ("recipe string steps", "recipe", 'name: r\ntrain: {steps: "600"}\n', [(2, "train.steps", "must be a whole number (got '600')")]),
    ("recipe bool steps", "recipe", "name: r\ntrain: {steps: true}\n", [(2, "train.steps", "must be a whole number (got true)")]),
    ("recipe duplicate key", "recipe", "name: r\ntrain:\n  steps: 3\n  steps: 4\n", [(4, "train.steps", "duplicate key (first at line 3)")]),
    ("recipe inf lr", "recipe", "name: r\ntrain:\n  lr: .inf\n", [(3, "train.lr", "must be a finite number (got .inf)")]),
    ("recipe two problems", "recipe", "name: r\ntrain:\n  lr: .nan\ncollect:\n  workerz: 2\n",
     [(3, "train.lr", "must be a finite number (got .nan)"), (5, "collect.workerz", "unknown key (did you mean 'workers'?)")]),
    # 4. hints only from the keys valid there
    ("no hint from another section", "task", _edit("  size_mm: [100, 100, 25]", "  size_mm: [100, 100, 25]\n  thickness_mm: 3"),
     [(8, "board.thickness_mm", "unknown key")]),
    # 5. the YAML's words
    ("section is a list", "task", _edit("board:\n  position_mm: [450, 0, 25]\n  size_mm: [100, 100, 25]", "board: [1, 2]"),
     [(5, "board", "must be a mapping (got a list)")]),
    # 6. a directory
    ("task directory", "task", None, [(None, None, "is a directory, not a task file (give a file such as tasks/NAME.yaml, or a task name)")]),
    ("recipe directory", "recipe", None, [(None, None, "is a directory, not a recipe file")]),
]


def _listing(folder: Path) -> list[tuple[str, int, int]]:
    return sorted((str(p.relative_to(folder)), p.stat().st_size, p.stat().st_mtime_ns) for p in folder.rglob("*"))


@pytest.mark.parametrize(("kind", "text", "expected"), [c[1:] for c in CORPUS], ids=[c[0] for c in CORPUS])
def test_bad_input_exits_2_with_one_line_per_problem(tmp_path, kind, text, expected):
    given = "bad.yaml"
    if text is None:
        given = "bad/"
        (tmp_path / "bad").mkdir()
    else:
        (tmp_path / given).write_text(text, encoding="utf-8")
    if kind == "task":
        args = ["validate", given]
    else:
        args = ["run", "--task", "square_peg", "--recipe", given, "--dry-run"]
    before = _listing(tmp_path)
    env = {**os.environ, "COLUMNS": "80", "NO_COLOR": "1"}  # long lines must stay one line anyway
    result = subprocess.run([sys.executable, "-m", "insertionctl", *args], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2, (result.returncode, result.stdout, result.stderr)
    assert "Traceback" not in result.stdout + result.stderr
    assert result.stdout == ""
    lines = result.stderr.splitlines()
    assert len(lines) == len(expected), lines
    for line, (number, field, message) in zip(lines, expected):
        where = given if number is None else f"{given}:{number}"
        head = f"{where}: {field}" if field else f"{where}: "  # a deep path is cut with "..."
        assert line.startswith(head) and line.endswith(f": {message}"), (line, head, message)
    assert _listing(tmp_path) == before
