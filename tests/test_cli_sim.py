"""The oracle and show commands end to end, through the CLI."""

import json

import numpy as np
from PIL import Image
from typer.testing import CliRunner

from insertionctl.cli import app

runner = CliRunner()


def test_oracle_command_writes_results(tmp_path):
    res = runner.invoke(app, ["oracle", "--task", "usb", "--trials", "3", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["trials"] == 3 and summary["successes"] == 3
    rows = [json.loads(line) for line in (tmp_path / "trials.jsonl").read_text().splitlines()]
    assert [r["trial"] for r in rows] == [0, 1, 2]
    assert all(r["insertion_error_mm"] < 1.0 for r in rows)
    pair = np.asarray(Image.open(tmp_path / "approach.png"))
    assert pair.shape == (64, 128, 3)
    assert "3/3 inserted" in res.output


def test_oracle_negative_control_through_cli(tmp_path):
    res = runner.invoke(app, ["oracle", "--task", "square_peg", "--trials", "1", "--offset-mm", "3"])
    assert res.exit_code == 0, res.output
    assert "0/1 inserted" in res.output


def test_show_writes_both_views_and_overview(tmp_path):
    res = runner.invoke(app, ["show", "--task", "half_circle", "--out", str(tmp_path), "--image-size", "64"])
    assert res.exit_code == 0, res.output
    for pose in ("approach", "inserted"):
        left = np.asarray(Image.open(tmp_path / f"{pose}_left.png"))
        right = np.asarray(Image.open(tmp_path / f"{pose}_right.png"))
        assert left.shape == right.shape == (64, 64, 3)
        assert not np.array_equal(left, right)
        assert (tmp_path / f"{pose}_overview.png").stat().st_size > 1000
    assert (tmp_path / "sheet.png").exists()


def test_bad_task_gives_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\nboard: {size_mm: [1, 2]}\n")
    res = runner.invoke(app, ["oracle", "--task", str(bad), "--trials", "1", "--out", str(tmp_path / "o")])
    assert res.exit_code == 2
    assert "Traceback" not in res.output
    assert not (tmp_path / "o").exists()
