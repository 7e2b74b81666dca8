"""Numbers in task files: non-finite ones are refused anywhere, every quantity has a sane range."""

from __future__ import annotations

import math

import pytest
import yaml
from conftest import BASE, walk

from insertionctl.spec import SpecError, load_task, load_task_document, resolve_task

SHIPPED = ["ac_2pin", "half_circle", "lock_3step", "round_peg", "square_peg", "usb"]


def format_path(loc) -> str:
    """`socket.holes[0].depth_mm`, as problems print it."""
    return "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in loc).lstrip(".")


def _clean(data):
    """A model dump as YAML data: optional fields left out rather than null."""
    if isinstance(data, dict):
        return {k: _clean(v) for k, v in data.items() if v is not None}
    if isinstance(data, list):
        return [_clean(v) for v in data]
    return data


def _numbers(data):
    """The location of every number in `data`."""
    return [loc for loc, v in walk(data) if isinstance(v, (int, float)) and not isinstance(v, bool)]


def _full_lock_task() -> dict:
    """lock_3step with every default written out and every optional number given, so the
    sweep below reaches every numeric field of the schema but the other profile kinds'."""
    doc = _clean(load_task_document(resolve_task("lock_3step")).model_dump())
    doc["socket"]["insertion_depth_mm"] = 12.0
    doc["plug"]["pin_length_mm"] = 17.0
    doc["plug"]["pins"] = [{"profile": {"kind": "rectangle", "width_mm": 7.2, "height_mm": 1.7}}]
    doc["grasp"]["height_mm"] = 20.0
    doc["final_pose"] = {"position_mm": [490.0, -25.0, 100.0], "rpy_deg": [180.0, 0.0, 0.0]}
    doc["execution"]["engaged_depth_mm"] = 2.0
    doc["collection"]["grasp_yaws_deg"] = [0.0, 15.0, -15.0]  # the written-out grasp_yaws_centre needs them
    return doc


FULL = _full_lock_task()
LOCS = list(_numbers(FULL))
# (YAML value, what the message must show)
BAD = [(math.nan, ".nan"), (math.inf, ".inf"), (1e30, "1e+30"), (-1e30, "-1e+30")]


def _set(data, loc, value):
    for part in loc[:-1]:
        data = data[part]
    data[loc[-1]] = value


def _problems(tmp_path, data, stem):
    path = tmp_path / f"{stem}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    with pytest.raises(SpecError) as info:
        load_task(path)
    return info.value.problems


def test_full_document_is_valid_and_has_every_number(tmp_path):
    path = tmp_path / "lock_3step.yaml"
    path.write_text(yaml.safe_dump(FULL, sort_keys=False), encoding="utf-8")
    load_task(path)
    assert len(LOCS) > 70


@pytest.mark.parametrize(("value", "shown"), BAD, ids=[b[1] for b in BAD])
def test_every_number_refuses_non_finite_and_absurd_values(tmp_path, value, shown):
    """`.nan`, `.inf` and +-1e30 in any number of the document is a problem at that field,
    naming the value; before, nan and inf passed everywhere and 1e30 in most places."""
    import copy

    missed = []
    for loc in LOCS:
        data = copy.deepcopy(FULL)
        _set(data, loc, value)
        problems = _problems(tmp_path, data, "lock_3step")
        here = [p for p in problems if p.path == format_path(loc)]
        if not here or shown not in here[0].message or here[0].line is None:
            missed.append((format_path(loc), [str(p) for p in problems]))
    assert not missed


@pytest.mark.parametrize("name", SHIPPED)
def test_profile_numbers_of_every_shipped_task_refuse_nan(tmp_path, name):
    data = yaml.safe_load(resolve_task(name).read_text())
    holes = [loc for loc in _numbers(data) if loc[:2] == ("socket", "holes")]
    assert holes
    for loc in holes:
        broken = yaml.safe_load(resolve_task(name).read_text())
        _set(broken, loc, math.nan)
        problems = _problems(tmp_path, broken, name)
        here = [(p.path, p.message) for p in problems if p.line is not None and p.file.endswith(f"{name}.yaml")]
        assert (format_path(loc), "must be a finite number (got .nan)") in here, [str(p) for p in problems]


# The issue's examples, by hand: (replacement of BASE text, path, message)
EXAMPLES = [
    (("  size_mm: [100, 100, 25]", "  size_mm: [100, 100, 25]\n  yaw_deg: .nan"), "board.yaw_deg", "must be a finite number (got .nan)"),
    (("[450, 0, 25]", "[.inf, 0, 25]"), "board.position_mm[0]", "must be a finite number (got .inf)"),
    (("      depth_mm: 12", "      offset_mm: [.nan, 0]\n      depth_mm: 12"), "socket.holes[0].offset_mm[0]", "must be a finite number (got .nan)"),
    (("[100, 100, 25]", "[1e300, 100, 25]"), "board.size_mm[0]", "must be <= 5000 (got 1e+300)"),
    (("clearance_mm: 0.5", "clearance_mm: 0.5\n  mass_kg: 1e30"), "plug.mass_kg", "must be <= 10 (got 1e+30)"),
    (("clearance_mm: 0.5", "clearance_mm: 0.5\n  mass_kg: 0.0001"), "plug.mass_kg", "must be >= 0.001 (got 0.0001)"),
    (("  size_mm: [100, 100, 25]", "  size_mm: [100, 100, 25]\n  yaw_deg: 1e9"), "board.yaw_deg", "must be <= 360 (got 1e+09)"),
    (("  size_mm: [100, 100, 25]", "  size_mm: [100, 100, 25]\n  friction: 1e9"), "board.friction", "must be <= 10 (got 1e+09)"),
    ((None, "evaluation: {trials: 1000000000000000000000000000000}\n"), "evaluation.trials", "must be <= 1000000 (got 1000000000000000000000000000000)"),
    ((None, "evaluation: {timeout_s: 1e12}\n"), "evaluation.timeout_s", "must be <= 3600 (got 1e+12)"),
    (("clearance_mm: 0.5", "clearance_mm: -.inf"), "plug.clearance_mm", "must be a finite number (got -.inf)"),
    ((None, "grasp: {slip: {max_force_n: .nan}}\n"), "grasp.slip.max_force_n", "must be a finite number (got .nan)"),
]


@pytest.mark.parametrize(("edit", "path", "message"), EXAMPLES, ids=[e[1] for e in EXAMPLES])
def test_issue_examples(write_task, edit, path, message):
    old, new = edit
    text = BASE + new if old is None else BASE.replace(old, new)
    with pytest.raises(SpecError) as info:
        load_task(write_task(text))
    lines = [str(p) for p in info.value.problems]
    assert len(lines) == 1 and lines[0].startswith("t.yaml:") and lines[0].endswith(f": {path}: {message}"), lines


def test_shipped_tasks_stay_valid():
    for name in SHIPPED:
        load_task(resolve_task(name))
