"""The code stamp every stage.json carries: the commit it names must be the checkout's."""

import json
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
    assert cv.code_version() == {"version": __version__, "commit": None, "dirty": None}


def test_a_stage_is_stamped_with_the_code_it_began_with_and_names_a_checkout_that_moved(monkeypatch, tmp_path):
    from typer.testing import CliRunner

    import insertionctl.pipeline as pipeline
    from insertionctl.cli import app
    from insertionctl.evaluate.records import commit_label

    before = {"version": __version__, "commit": "a" * 40, "dirty": False}
    after = {"version": __version__, "commit": "b" * 40, "dirty": True}
    stamps = iter([before, after])
    monkeypatch.setattr(pipeline, "code_version", lambda: next(stamps))  # the checkout moves on mid-stage
    recipe = tmp_path / "r.yaml"
    recipe.write_text("name: stamp\neval: {policies: [oracle], trials: 1, record: 0}\n")
    out = tmp_path / "run"
    result = CliRunner().invoke(app, ["run", "--task", "square_peg", "--recipe", str(recipe), "--out", str(out),
                                      "--only", "eval:oracle"])
    assert result.exit_code == 0, result.output
    done = json.loads((out / "eval" / "oracle" / "stage.json").read_text())
    assert done["code"] == before and done["code_at_end"] == after
    assert commit_label(done) == "aaaaaaa..bbbbbbb+edits"
    # a checkout that stays put is stamped once
    stamps = iter([before, before])
    monkeypatch.setattr(pipeline, "code_version", lambda: next(stamps))
    result = CliRunner().invoke(app, ["run", "--task", "square_peg", "--recipe", str(recipe), "--out", str(out),
                                      "--only", "eval:oracle", "--force", "eval:oracle"])
    assert result.exit_code == 0, result.output
    done = json.loads((out / "eval" / "oracle" / "stage.json").read_text())
    assert done["code"] == before and "code_at_end" not in done and commit_label(done) == "aaaaaaa"
