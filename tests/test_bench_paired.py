"""bench/paired_trials.py reads evaluations trial for trial: gains and losses against the
first, over the trials all have finished, and refuses evaluations of other trials."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.paired_trials import table, unpaired  # noqa: E402


def trial(i, success, time_s, start=0.0):
    return {"trial": i, "success": success, "time_s": time_s, "peak_force_n": 10.0 + i,
            "start_grip": [start, 0.0], "start_offset_mm": [1.0 + i, 2.0, 3.0]}


def test_gains_losses_and_changed_times_are_counted_over_the_shared_trials():
    alone = [trial(0, True, 1.0), trial(1, False, 10.0), trial(2, False, 10.0), trial(3, True, 2.0)]
    search = [trial(0, False, 10.0), trial(1, True, 3.0), trial(2, True, 4.0)]  # still running: 3 trials
    text = table([("alone", alone), ("search", search)])
    assert "First 3 trials" in text
    assert "| alone | 1/3 | 7.00 | 11.0 | - | - |" in text
    assert "| search | 2/3 | 5.67 | 11.0 | +2 / -1 | 3 |" in text


def test_other_trials_are_refused():
    a = [trial(0, True, 1.0), trial(1, True, 1.0)]
    b = [trial(0, True, 1.0), trial(1, True, 1.0, start=0.001)]
    assert unpaired([("a", a), ("a again", a)], 2) is None
    assert "trial 1" in unpaired([("a", a), ("b", b)], 2)
