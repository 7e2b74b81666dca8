"""The code stamp every stage.json carries: the commit it names must be the checkout's."""

import shutil
import subprocess
from pathlib import Path

import pytest

from insertionctl import __version__
from insertionctl.code_version import PACKAGE, code_version

ROOT = Path(__file__).resolve().parents[1]


def _git(*args):
    return subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True)


@pytest.mark.skipif(shutil.which("git") is None or _git("rev-parse", "HEAD").returncode != 0,
                    reason="not a git checkout")
def test_the_stamp_names_the_checkouts_commit_and_whether_the_package_is_edited():
    v = code_version()
    assert v["version"] == __version__
    assert v["commit"] == _git("rev-parse", "HEAD").stdout.strip()
    edited = _git("status", "--porcelain", "--untracked-files=no", "--", str(PACKAGE)).stdout.strip()
    assert v["dirty"] is bool(edited)


def test_outside_a_checkout_the_stamp_has_no_commit(monkeypatch, tmp_path):
    import insertionctl.code_version as cv

    monkeypatch.setattr(cv, "PACKAGE", tmp_path)  # a folder no git repository holds
    cv.code_version.cache_clear()
    try:
        v = cv.code_version()
        assert v == {"version": __version__, "commit": None, "dirty": None}
    finally:
        cv.code_version.cache_clear()
