"""bench/peak_trace.py: trial ranges parse, and a peak is described where it is, with the height,
the distance off the axis and the TCP's speed just before it, in the units it prints."""

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.peak_trace import describe, trial_numbers  # noqa: E402


def test_trial_ranges_and_lists():
    assert trial_numbers("0-3,7") == [0, 1, 2, 3, 7]
    assert trial_numbers("12") == [12]


def landing(samples: int = 40, at: int = 30) -> np.ndarray:
    """A plug lowered at 20 mm/s, 0.3 mm off in x and 0.4 mm in y, landing at sample `at` with 15 N."""
    rows = []
    for k in range(samples):
        t = 0.002 * k
        z = 0.1 - 0.020 * t if k <= at else 0.1 - 0.020 * 0.002 * at
        force = (0.0, 0.0, -15.0 if k == at else -0.5)
        rows.append((t, -1e-4 if k >= at else 1e-3, 3e-4, 4e-4, math.radians(0.5), *force, z))
    return np.array(rows)


def test_the_peak_is_described_at_its_sample_with_the_speed_before_it():
    line = describe(landing(), samples=0)
    assert len(line) == 1
    text = line[0]
    assert "peak 15.0 N at 0.060 s" in text
    assert "height -0.10 mm" in text and "0.50 mm off the axis" in text and "yaw +0.50 deg" in text
    assert "TCP -20.0 mm/s before" in text


def test_samples_either_side_are_printed_on_request():
    lines = describe(landing(), samples=2)
    assert len(lines) == 1 + 5
    assert "|F| 15.00" in lines[3]
