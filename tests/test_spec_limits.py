"""Bounded YAML loading, for task files and recipes alike: file size, nesting depth, alias
expansion and recursive aliases each end in one `file:line: path: reason` line."""

from __future__ import annotations

import pytest
from conftest import BASE

from insertionctl.learn.recipe import RecipeError, load_recipe
from insertionctl.spec import SpecError, load_task

# the limits, as documented in insertionctl.spec.document
MAX_DEPTH, MAX_NODES, MAX_FILE_BYTES = 64, 100_000, 1 << 20


def laughs(levels: int = 9, width: int = 9) -> str:
    """The "billion laughs": `levels` anchors, each a list of `width` aliases of the one before
    (9 ** 9 = 387 million values from about 1.2 kB)."""
    text = "lol0: &lol0 [" + ", ".join(["lol"] * width) + "]\n"
    for i in range(1, levels):
        text += f"lol{i}: &lol{i} [" + ", ".join([f"*lol{i - 1}"] * width) + "]\n"
    return text


def deep_aliases() -> str:
    """An anchor nesting 40 levels, then an alias of it 40 levels down: each shallow as
    written, 81 levels deep once expanded."""
    return "d0: &d0 " + "[" * 40 + "]" * 40 + "\n" + "d1: " + "[" * 39 + "*d0" + "]" * 39 + "\n"


# (case, text appended to a valid document, snippet on the reported line, path, message fragment)
CASES = [
    ("billion laughs", laughs(), "lol5: &lol5", "lol5", f"expands to more than {MAX_NODES} values once aliases are expanded"),
    ("self-referencing alias", "tags: &a [x, *a]\n", "tags: &a", "tags[1]", "alias *a is inside the value it refers to (a recursive alias)"),
    ("alias to its own mapping", "extra: &m {a: 1, b: *m}\n", "extra: &m", "extra.b", "alias *m is inside the value it refers to"),
    ("3000 nested brackets", "tags: " + "[" * 3000 + "]" * 3000 + "\n", "tags: [[[", "tags[0][0][0]", f"nested deeper than {MAX_DEPTH} levels"),
    ("3000 nested mappings", "tags: " + "{a: " * 3000 + "1" + "}" * 3000 + "\n", "tags: {a:", "tags.a.a.a", f"nested deeper than {MAX_DEPTH} levels"),
    ("deep through aliases", deep_aliases(), "d1: ", "d1[0][0]", f"nested deeper than {MAX_DEPTH} levels once aliases are expanded"),
]


def _task(tmp_path, tail: str) -> tuple:
    text = BASE + tail
    path = tmp_path / "t.yaml"
    path.write_text(text, encoding="utf-8")
    return path, text


def _recipe(tmp_path, tail: str) -> tuple:
    text = "name: r\n" + tail
    path = tmp_path / "r.yaml"
    path.write_text(text, encoding="utf-8")
    return path, text


def _line(text: str, snippet: str) -> int:
    return next(i + 1 for i, line in enumerate(text.splitlines()) if line.startswith(snippet))


def _one_line(problems, path, line, field, fragment):
    assert len(problems) == 1, [str(p) for p in problems]
    (p,) = problems
    assert (p.file, p.line) == (str(path), line), str(p)
    assert p.path.startswith(field) and fragment in p.message, str(p)
    assert "\n" not in str(p) and len(str(p)) < 300


@pytest.mark.parametrize("kind", ["task", "recipe"])
@pytest.mark.parametrize(("tail", "where", "field", "fragment"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_limits(tmp_path, kind, tail, where, field, fragment):
    # no clock here: the one-line error itself shows the limit tripped (past it the loader ran
    # out of memory or recursion instead of answering)
    write, load, error = (_task, load_task, SpecError) if kind == "task" else (_recipe, load_recipe, RecipeError)
    path, text = write(tmp_path, tail)
    with pytest.raises(error) as info:
        load(path)
    _one_line(info.value.problems, path, _line(text, where), field, fragment)
    if kind == "recipe":
        assert str(info.value) == str(info.value.problems[0])


def test_a_few_aliases_are_fine(tmp_path):
    path, _ = _task(tmp_path, laughs(levels=3, width=9))  # 9 ** 3 = 729 values
    with pytest.raises(SpecError) as info:
        load_task(path)
    # past the limits, only the schema speaks: the top-level keys are unknown
    assert [p.path for p in info.value.problems] == ["lol0", "lol1", "lol2"]
    assert all(p.message == "unknown key" for p in info.value.problems)


@pytest.mark.parametrize("load, error", [(load_task, SpecError), (load_recipe, RecipeError)], ids=["task", "recipe"])
def test_file_too_large(tmp_path, load, error):
    path = tmp_path / "t.yaml"
    path.write_text(BASE + "# " + "x" * MAX_FILE_BYTES + "\n", encoding="utf-8")
    with pytest.raises(error) as info:
        load(path)
    assert str(info.value) == f"{path}: file too large: a {'task' if load is load_task else 'recipe'} file may be at most 1048576 bytes (1 MiB)"


def test_just_under_the_size_limit_loads(tmp_path):
    path = tmp_path / "t.yaml"
    text = BASE + "# padding\n"
    path.write_text(text + "#" * (MAX_FILE_BYTES - len(text) - 1) + "\n", encoding="utf-8")
    assert path.stat().st_size == MAX_FILE_BYTES
    assert load_task(path).name == "t"


@pytest.mark.parametrize("load, error", [(load_task, SpecError), (load_recipe, RecipeError)], ids=["task", "recipe"])
@pytest.mark.parametrize(
    ("tail", "message"),
    [
        ("tags: [" + "9" * 5000 + "]\n", "tags[0]: integer too long: 5000 digits (at most 100)"),
        ("tags: [2001-02-30]\n", "tags[0]: invalid date '2001-02-30': day is out of range for month"),
        ("tags: [\"\x00\"]\n", "YAML syntax error: unacceptable character #x0000 (special characters are not allowed)"),
    ],
    ids=["long integer", "impossible date", "NUL character"],
)
def test_unreadable_scalars_are_one_line(tmp_path, load, error, tail, message):
    """Scalars PyYAML cannot construct used to escape as ValueError / ReaderError tracebacks."""
    path = tmp_path / "t.yaml"
    text = (BASE if load is load_task else "name: r\n") + tail
    path.write_text(text, encoding="utf-8")
    with pytest.raises(error) as info:
        load(path)
    assert str(info.value) == f"{path}:{len(text.splitlines())}: {message}"


def test_nesting_at_the_limit_is_allowed(tmp_path):
    # the root mapping is level 1, the list `tags` holds level 2: 63 brackets reach exactly 64
    path, _ = _task(tmp_path, "tags: " + "[" * 63 + "]" * 63 + "\n")
    with pytest.raises(SpecError) as info:
        load_task(path)
    assert [p.message for p in info.value.problems] == ["must be a string (got a list)"]
    path, _ = _task(tmp_path, "tags: " + "[" * 64 + "]" * 64 + "\n")
    with pytest.raises(SpecError) as info:
        load_task(path)
    assert "nested deeper than 64 levels" in str(info.value)
