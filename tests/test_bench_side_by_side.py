"""The side-by-side bench scripts (bench/execution.py, bench/contact_step.py) reuse a variant's
trials only when the same network made them."""

import json
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.contact_step import evaluate  # noqa: E402


def test_a_folder_holding_another_networks_trials_is_refused_not_reported(tmp_path):
    out = tmp_path / "usb_c" / "seed0" / "faster"
    out.mkdir(parents=True)
    made_by = tmp_path / "runs" / "usb_c" / "seed1" / "train"
    (out / "summary.json").write_text(json.dumps({"checkpoint": str(made_by), "successes": 197, "trials": 200}))
    with pytest.raises(SystemExit, match="seed1/train"):
        evaluate("tasks/usb_c.yaml", "delta", tmp_path / "runs" / "usb_c" / "seed0" / "train", 200, out)
    # the same network's trials are reused as they are: no evaluation is started
    assert evaluate("tasks/usb_c.yaml", "delta", made_by, 200, out) == out


def test_a_copy_of_the_same_network_counts_as_the_same(tmp_path):
    from bench.contact_step import same_network

    study, copy, other = (tmp_path / name / "train" for name in ("study", "bench", "other"))
    for folder, weights in ((study, b"w1"), (copy, b"w1"), (other, b"w2")):
        folder.mkdir(parents=True)
        (folder / "policy.safetensors").write_bytes(weights)
    assert same_network(study, copy) and same_network(study, study)
    assert not same_network(study, other)
    assert not same_network(study, tmp_path / "missing" / "train")
