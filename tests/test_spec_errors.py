"""Broken task files: every problem is one `file:line: path: message` line, all collected."""

from __future__ import annotations

import re

import pytest
from conftest import BASE, line_of

from insertionctl.spec import SpecError, load_task

HOLE = "    - profile: {kind: rectangle, width_mm: 10, height_mm: 6}\n      depth_mm: 12\n"
LOCK = "  lock: {radius_mm: 9, lower_deg: -5, upper_deg: 95}\n"


def problems_of(path):
    with pytest.raises(SpecError) as info:
        load_task(path)
    return info.value.problems


def only_problem(path):
    problems = problems_of(path)
    assert len(problems) == 1, [str(p) for p in problems]
    return problems[0]


def test_unknown_key_has_file_line_path_and_hint(write_task):
    text = BASE.replace("clearance_mm: 0.5", "clearance_mm: 0.5\n  clearence_mm: 0.5")
    problem = only_problem(write_task(text))
    assert str(problem) == f"t.yaml:{line_of(text, 'clearence_mm')}: plug.clearence_mm: unknown key (did you mean 'clearance_mm'?)"


def test_negative_size_message(write_task):
    text = BASE.replace("width_mm: 10", "width_mm: -3")
    assert str(only_problem(write_task(text))) == "t.yaml:10: socket.holes[0].profile.width_mm: must be > 0 (got -3)"


def test_missing_required_field_points_at_its_section(write_task):
    text = BASE.replace("  clearance_mm: 0.5\n", "  mass_kg: 0.1\n")
    problem = only_problem(write_task(text))
    assert (problem.line, problem.path, problem.message) == (line_of(text, "plug:"), "plug.clearance_mm", "required field missing")


def test_string_is_not_a_number(write_task):
    problem = only_problem(write_task(BASE.replace("depth_mm: 12", 'depth_mm: "12"')))
    assert (problem.path, problem.message) == ("socket.holes[0].depth_mm", "must be a number (got '12')")


def test_vector_length(write_task):
    problem = only_problem(write_task(BASE.replace("[450, 0, 25]", "[450, 0]")))
    assert (problem.line, problem.path, problem.message) == (6, "board.position_mm", "must have exactly 3 items (got 2)")


def test_bad_profile_kind(write_task):
    problem = only_problem(write_task(BASE.replace("kind: rectangle", "kind: hexagon")))
    assert problem.path == "socket.holes[0].profile.kind"
    assert "'hexagon'" in problem.message and "'rectangle'" in problem.message


def test_unknown_colour(write_task):
    problem = only_problem(write_task(BASE.replace("  size_mm: [100, 100, 25]", "  size_mm: [100, 100, 25]\n  color: gery")))
    assert (problem.line, problem.path) == (8, "board.color")
    assert "unknown colour 'gery'" in problem.message


# (case, replacement of BASE text, snippet on the expected line, expected path, message fragment)
CROSS_FIELD = [
    ("clearance zero", ("clearance_mm: 0.5", "clearance_mm: 0"), "clearance_mm", "plug.clearance_mm", "must be > 0 (got 0)"),
    ("clearance eats pin", ("clearance_mm: 0.5", "clearance_mm: 3"), "clearance_mm", "plug.clearance_mm", "leaves no pin for socket.holes[0] (rectangle): must be < 3"),
    (
        "explicit pin too big",
        ("clearance_mm: 0.5", "clearance_mm: 0.5\n  pins:\n    - profile: {kind: rectangle, width_mm: 9.5, height_mm: 5}"),
        "width_mm: 9.5",
        "plug.pins[0].profile.width_mm",
        "does not fit socket.holes[0] with 0.5 mm clearance: must be <= 9 (got 9.5)",
    ),
    (
        "explicit pin kind",
        ("clearance_mm: 0.5", "clearance_mm: 0.5\n  pins:\n    - profile: {kind: circle, diameter_mm: 4}"),
        "diameter_mm: 4",
        "plug.pins[0].profile.kind",
        "must match socket.holes[0]'s kind 'rectangle'",
    ),
    (
        "explicit pin count",
        ("clearance_mm: 0.5", "clearance_mm: 0.5\n  pins: []"),
        "pins: []",
        "plug.pins",
        "needs one pin per hole: 1 (got 0)",
    ),
    ("hole off board", ("      depth_mm: 12", "      offset_mm: [44, 0]\n      depth_mm: 12"), "kind: rectangle", "socket.holes[0]", "not inside the board with a 3 mm margin"),
    (
        "holes overlap",
        (HOLE, HOLE + "    - profile: {kind: circle, diameter_mm: 6}\n      offset_mm: [7, 0]\n      depth_mm: 12\n"),
        "kind: circle",
        "socket.holes[1]",
        "overlaps socket.holes[0]",
    ),
    ("hole through board", ("depth_mm: 12", "depth_mm: 25"), "depth_mm", "socket.holes[0].depth_mm", "must be < the board thickness 25 mm (got 25)"),
    (
        "insertion deeper than hole",
        ("  holes:", "  insertion_depth_mm: 13\n  holes:"),
        "insertion_depth_mm",
        "socket.insertion_depth_mm",
        "must be <= every hole depth; socket.holes[0] is 12 mm deep (got 13)",
    ),
    (
        "pins shorter than insertion",
        ("clearance_mm: 0.5", "clearance_mm: 0.5\n  pin_length_mm: 8"),
        "pin_length_mm",
        "plug.pin_length_mm",
        "must be >= the insertion depth 12 mm (got 8)",
    ),
    ("rotate without lock", (None, "steps: [{kind: insert}, {kind: rotate, angle_deg: 90}]\n"), "steps:", "steps[1]", "a rotate step needs a socket.lock"),
    (
        "rotate past lock limit",
        ("  holes:", LOCK + "  holes:", None, "steps:\n  - kind: insert\n  - {kind: rotate, angle_deg: 120}\n"),
        "angle_deg: 120",
        "steps[1].angle_deg",
        "turns the lock to 120 deg, outside its limits [-5, 95]",
    ),
    ("first step not insert", ("  holes:", LOCK + "  holes:", None, "steps:\n  - {kind: rotate, angle_deg: 10}\n"), "- {kind: rotate", "steps[0].kind", "the first step must be an insert"),
    (
        "lock with two holes",
        ("  holes:", LOCK + "  holes:", HOLE, HOLE + "    - profile: {kind: circle, diameter_mm: 4}\n      offset_mm: [20, 0]\n      depth_mm: 12\n"),
        "lock:",
        "socket.lock",
        "a lock needs exactly one hole, its keyway (got 2)",
    ),
    (
        "keyway outside lock",
        ("  holes:", "  lock: {radius_mm: 5, lower_deg: 0, upper_deg: 90}\n  holes:"),
        "kind: rectangle",
        "socket.holes[0]",
        "must fit inside the lock cylinder (radius 5 mm; hole reaches 5.831 mm)",
    ),
    (
        "non-convex polygon",
        ("{kind: rectangle, width_mm: 10, height_mm: 6}", "{kind: polygon, vertices_mm: [[-3, -3], [3, -3], [0, 0], [3, 3], [-3, 3]]}"),
        "polygon",
        "socket.holes[0].profile.vertices_mm",
        "must be a strictly convex polygon",
    ),
    (
        "off-centre polygon",
        ("{kind: rectangle, width_mm: 10, height_mm: 6}", "{kind: polygon, vertices_mm: [[0, 0], [6, 0], [6, 6], [0, 6]]}"),
        "polygon",
        "socket.holes[0].profile.vertices_mm",
        "must be centred on their bounding box (its centre is at [3, 3])",
    ),
    (
        "trapezoid top width",
        ("{kind: rectangle, width_mm: 10, height_mm: 6}", "{kind: trapezoid, width_mm: 10, top_width_mm: 0, height_mm: 6}"),
        "trapezoid",
        "socket.holes[0].profile.top_width_mm",
        "must be > 0 (got 0)",
    ),
    (
        "corner radius too big",
        ("{kind: rectangle, width_mm: 10, height_mm: 6}", "{kind: rounded_rectangle, width_mm: 10, height_mm: 6, corner_radius_mm: 4}"),
        "rounded_rectangle",
        "socket.holes[0].profile.corner_radius_mm",
        "must be <= min(width, height) / 2 = 3 (got 4)",
    ),
    (
        "half-circle pin needs 4c",
        (
            "{kind: rectangle, width_mm: 10, height_mm: 6}\n      depth_mm: 12",
            "{kind: half_circle, diameter_mm: 10}\n      depth_mm: 12",
            "clearance_mm: 0.5",
            "clearance_mm: 0.5\n  pins:\n    - profile: {kind: half_circle, diameter_mm: 9}",
        ),
        "diameter_mm: 9",
        "plug.pins[0].profile.diameter_mm",
        "must be <= 8 (got 9)",
    ),
    (
        "lock limits exclude 0",
        ("  holes:", "  lock: {radius_mm: 9, lower_deg: 10, upper_deg: 95}\n  holes:"),
        "lock:",
        "socket.lock.lower_deg",
        "limits must satisfy lower <= 0 <= upper",
    ),
    (
        "body smaller than pins",
        ("clearance_mm: 0.5", "clearance_mm: 0.5\n  body_size_mm: [8, 20, 10]"),
        "body_size_mm",
        "plug.body_size_mm",
        "must cover the pins: x >= 9, y >= 5 (got 8, 20)",
    ),
    ("grasp beside the body", (None, "grasp: {offset_mm: [0, 7]}\n"), "grasp:", "grasp.offset_mm", "|y| <= 6.5 (got 0, 7)"),
    ("grasp off the body", (None, "grasp: {height_mm: 50}\n"), "grasp:", "grasp.height_mm", "must be on the plug body, between 17 and 32 (got 50)"),
    ("name is not the stem", ("name: t", "name: other"), "name:", "name", "must equal the file name 't' (got 'other')"),
    ("tilt limited where the data teach tilt", (None, "collection: {tilt0_deg: 1}\nexecution: {tilt_limit_deg: 0}\n"),
     "execution:", "execution.tilt_limit_deg", "must be null when collection.tilt0_deg is above 0 (got 1)"),
    ("duplicate key", ("depth_mm: 12", "depth_mm: 12\n      depth_mm: 11"), "depth_mm: 11", "socket.holes[0].depth_mm", "duplicate key (first at line 11)"),
]


def _apply(edits) -> str:
    text = BASE
    for old, new in zip(edits[::2], edits[1::2]):
        if old is None:
            text += new
        else:
            assert old in text, old
            text = text.replace(old, new)
    return text


@pytest.mark.parametrize(("edits", "where", "path", "message"), [c[1:] for c in CROSS_FIELD], ids=[c[0] for c in CROSS_FIELD])
def test_each_check_has_its_own_message_and_line(write_task, edits, where, path, message):
    text = _apply(edits)
    problem = only_problem(write_task(text))
    assert problem.path == path
    assert message in problem.message
    assert problem.line == line_of(text, where)
    assert str(problem).startswith(f"t.yaml:{problem.line}: {path}: ")


def test_all_problems_collected_across_sections(write_task):
    text = BASE.replace("width_mm: 10", "width_mm: -3").replace("name: t", "name: other")
    text = text.replace("clearance_mm: 0.5", "clearance_mm: 0.5\n  pin_length_mm: 1")
    text += "grasp: {height_mm: 99}\nsteps: [{kind: insert}, {kind: rotate, angle_deg: 5}]\n"
    problems = problems_of(write_task(text))
    # Schema errors and the checks not needing the broken socket are reported; checks that
    # need the socket (pin length, grasp height, lock for the rotate step) wait until it is fixed.
    assert [p.path for p in problems] == ["name", "socket.holes[0].profile.width_mm"]
    problems = problems_of(write_task(text.replace("width_mm: -3", "width_mm: 10")))
    assert [p.path for p in problems] == ["name", "plug.pin_length_mm", "grasp.height_mm", "steps[1]"]


def test_independent_cross_field_problems_all_reported(write_task):
    text = BASE.replace("depth_mm: 12", "depth_mm: 30").replace("name: t", "name: x")
    text += "steps: [{kind: insert}, {kind: rotate, angle_deg: 5}]\n"
    problems = problems_of(write_task(text))
    assert [p.path for p in problems] == ["name", "socket.holes[0].depth_mm", "steps[1]"]
    assert [p.line for p in problems] == sorted(p.line for p in problems)


def test_yaml_syntax_error_is_one_line(write_task):
    text = BASE.replace("  clearance_mm: 0.5", "  clearance_mm: [0.5\n  mass_kg: 1")
    problem = only_problem(write_task(text))
    assert problem.line is not None and problem.path == ""
    assert str(problem).startswith(f"t.yaml:{problem.line}: YAML syntax error: ")
    assert "\n" not in str(problem)


def test_missing_file_is_one_line(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    problem = only_problem(tmp_path / "gone.yaml")
    assert str(problem) == "gone.yaml: file not found"


@pytest.mark.parametrize(("text", "got"), [("", "an empty file"), ("- 1\n- 2\n", "a list"), ("42\n", "a number")])
def test_not_a_mapping(write_task, text, got):
    problem = only_problem(write_task(text))
    assert str(problem) == f"t.yaml:1: a task file must be a YAML mapping (got {got})"


def test_spec_error_str_is_all_lines(write_task):
    text = BASE.replace("width_mm: 10", "width_mm: -3").replace("name: t", "name: x")
    with pytest.raises(SpecError) as info:
        load_task(write_task(text))
    assert str(info.value).splitlines() == [str(p) for p in info.value.problems]
    assert len(info.value.problems) == 2


# (case, replacement of BASE text, path, the exact message): hints come from the keys valid
# where the unknown one is, never from another section's
HINTS = [
    ("board has no thickness", ("  size_mm: [100, 100, 25]", "  size_mm: [100, 100, 25]\n  thickness_mm: 3"), "board.thickness_mm", "unknown key"),
    ("a plug has no diameter", ("clearance_mm: 0.5", "clearance_mm: 0.5\n  diameter_mm: 3"), "plug.diameter_mm", "unknown key"),
    ("a rectangle has no diameter", ("height_mm: 6}", "height_mm: 6, diameter_mm: 6}"), "socket.holes[0].profile.diameter_mm", "unknown key"),
    ("a rectangle has no vertices", ("height_mm: 6}", "height_mm: 6, vertices_mm: [[0, 0]]}"), "socket.holes[0].profile.vertices_mm", "unknown key"),
    ("hole offset", ("      depth_mm: 12", "      offset: [0, 0]\n      depth_mm: 12"), "socket.holes[0].offset", "unknown key (did you mean 'offset_mm'?)"),
    ("noise in grasp", (None, "grasp: {noise: {positon_mm: [0, 0, 0]}}\n"), "grasp.noise.positon_mm", "unknown key (did you mean 'position_mm'?)"),
    ("top level", (None, "evalution: {trials: 3}\n"), "evalution", "unknown key (did you mean 'evaluation'?)"),
]


@pytest.mark.parametrize(("edits", "path", "message"), [c[1:] for c in HINTS], ids=[c[0] for c in HINTS])
def test_did_you_mean_only_suggests_keys_of_that_place(write_task, edits, path, message):
    problem = only_problem(write_task(_apply(edits)))
    assert (problem.path, problem.message) == (path, message)


def test_misspelled_step_key_suggests_the_steps_key(write_task):
    problems = problems_of(write_task(BASE + "steps: [{kind: insert}, {kind: rotate, angel_deg: 90}]\n"))
    assert [(p.path, p.message) for p in problems] == [
        ("steps[1].angle_deg", "required field missing"),
        ("steps[1].angel_deg", "unknown key (did you mean 'angle_deg'?)"),
    ]


# (case, replacement of BASE text, path, the exact message): the YAML's words, never pydantic's
# ("instance of BoardDoc", "Input should be", "Value error, ", "dictionary", Python type names)
WORDING = [
    ("section is a list", ("board:\n  position_mm: [450, 0, 25]\n  size_mm: [100, 100, 25]", "board: [1, 2]"), "board", "must be a mapping (got a list)"),
    ("section is a number", ("clearance_mm: 0.5", "clearance_mm: 0.5\n  pins: [{profile: 3}]"), "plug.pins[0].profile", "must be a mapping (got 3)"),
    ("profile is a word", ("profile: {kind: rectangle, width_mm: 10, height_mm: 6}", "profile: square"), "socket.holes[0].profile", "must be a mapping (got 'square')"),
    ("list is a mapping", ("  holes:\n" + HOLE, "  holes: {a: 1}\n"), "socket.holes", "must be a list (got a mapping)"),
    ("step is a number", (None, "steps: [3]\n"), "steps[0]", "must be a mapping (got 3)"),
    ("name is a number", ("name: t", "name: 12"), "name", "must be a string (got 12)"),
    ("tag is a mapping", (None, "tags: [{a: 1}]\n"), "tags[0]", "must be a string (got a mapping)"),
    ("switch is a word", (None, "grasp: {slip: {enabled: 'yes'}}\n"), "grasp.slip.enabled", "must be true or false (got 'yes')"),
    ("count is a float", (None, "evaluation: {trials: 2.5}\n"), "evaluation.trials", "must be a whole number (got 2.5)"),
    ("kind is a number", ("kind: rectangle", "kind: 3"), "socket.holes[0].profile.kind",
     "must be one of 'rectangle', 'rounded_rectangle', 'stadium', 'circle', 'half_circle', 'trapezoid', 'polygon' (got 3)"),
    ("literal", (None, "execution: {policy: 3}\n"), "execution.policy", "must be 'delta' or 'relation' (got 3)"),
    ("key is a number", ("clearance_mm: 0.5", "clearance_mm: 0.5\n  1: 2"), "plug", "key 1 must be a name (a string)"),
    ("odd key is quoted", ("clearance_mm: 0.5", "clearance_mm: 0.5\n  \"a b\": 2"), "plug['a b']", "unknown key"),
]


@pytest.mark.parametrize(("edits", "path", "message"), [c[1:] for c in WORDING], ids=[c[0] for c in WORDING])
def test_messages_speak_of_the_yaml(write_task, edits, path, message):
    problem = only_problem(write_task(_apply(edits)))
    assert (problem.path, problem.message) == (path, message)
    assert not re.search(r"instance of|Input should|Value error|dictionary|Doc\b|\b(dict|int|str|float|bool|NoneType)\b", problem.message)


def test_a_key_with_a_line_break_is_still_one_line(write_task):
    problem = only_problem(write_task(BASE.replace("clearance_mm: 0.5", 'clearance_mm: 0.5\n  "a\\nb\\u2028c": 2')))
    assert len(str(problem).splitlines()) == 1
    assert problem.message == "unknown key"


_HOLE = "    - profile: {kind: rectangle, width_mm: 10, height_mm: 6}\n      depth_mm: 12\n"


@pytest.mark.parametrize("extra, where, message", [
    ("      lobes:\n        - profile: {kind: rectangle, width_mm: 2, height_mm: 2}\n          offset_mm: [0, 9]\n",
     "socket.holes[0].lobes[0].offset_mm", "must touch or overlap the hole's profile"),
    ("      lobes:\n        - profile: {kind: rectangle, width_mm: 0.8, height_mm: 2}\n          offset_mm: [0, 3.5]\n",
     "socket.holes[0].lobes[0].profile", "leaves no pin with 0.5 mm clearance"),
    ("      lobes:\n        - profile: {kind: circle, diameter_mm: 2}\n          offset_mm: [0, 3.5]\n",
     "socket.holes[0].lobes[0].profile", "kind"),
    ("      posts:\n        - profile: {kind: rectangle, width_mm: 8, height_mm: 2}\n          height_mm: 5\n",
     "socket.holes[0].posts[0]", "leaves no pin wall around its bore"),
    ("      posts:\n        - profile: {kind: circle, diameter_mm: 2}\n          height_mm: 13\n",
     "socket.holes[0].posts[0].height_mm", "must be <= the hole depth 12 mm (got 13)"),
    ("      lobes:\n        - profile: {kind: rectangle, width_mm: 2, height_mm: 2}\n          offset_mm: [0, 3.5]\n"
     "      posts:\n        - profile: {kind: circle, diameter_mm: 1}\n          offset_mm: [0, 1.2]\n          height_mm: 5\n",
     "socket.holes[0].lobes[0].offset_mm", "reaches posts[0]'s bore"),
])
def test_lobes_and_posts_that_cannot_be_built_are_refused(write_task, extra, where, message):
    problem = only_problem(write_task(BASE.replace(_HOLE, _HOLE + extra)))
    assert problem.path.startswith(where) and message in str(problem), str(problem)


def test_a_lobe_counts_in_the_holes_reach_on_the_board(write_task):
    lobe = "      lobes:\n        - profile: {kind: rectangle, width_mm: 2, height_mm: 48}\n          offset_mm: [0, 24]\n"
    problem = only_problem(write_task(BASE.replace(_HOLE, _HOLE + lobe)))
    assert problem.path == "socket.holes[0]" and "not inside the board" in str(problem)
