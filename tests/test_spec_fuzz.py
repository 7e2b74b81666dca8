"""Property: a mutated shipped task file (or recipe) loads, or fails with a `SpecError`
(`RecipeError`) whose every problem is one line naming the file; never anything else."""

from __future__ import annotations

import dataclasses
import math
import re
from typing import get_args

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from insertionctl.learn.recipe import RECIPES_DIR, RecipeError, load_recipe
from insertionctl.spec import SpecError, list_tasks, load_task
from insertionctl.spec.schema import TaskDocument

from conftest import walk

TASKS = {p.stem: p.read_text(encoding="utf-8") for p in list_tasks()}
RECIPES = {p.stem: p.read_text(encoding="utf-8") for p in sorted(RECIPES_DIR.glob("*.yaml"))}


def _model_keys(model) -> set[str]:
    """Every key of the task schema: added keys are sometimes valid ones in the wrong place."""
    keys: set[str] = set()
    todo, seen = [model], set()
    while todo:
        tp = todo.pop()
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            if tp in seen:
                continue
            seen.add(tp)
            keys |= set(tp.model_fields)
            todo += [f.annotation for f in tp.model_fields.values()]
        else:
            todo += list(get_args(tp))
    return keys


def _numbers(value):
    """Every float or int in a TaskSpec (nested dataclasses and tuples)."""
    if dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            yield from _numbers(getattr(value, f.name))
    elif isinstance(value, (tuple, list)):
        for v in value:
            yield from _numbers(v)
    elif isinstance(value, (int, float)) and not isinstance(value, bool):
        yield value


KEYS = sorted(_model_keys(TaskDocument))
BAD_NUMBERS = [math.nan, math.inf, -math.inf, 1e300, -1e300, 1e30, -1.0, -1, 0, 0.0, -0.0, 1e-300, 10**30, -(10**30)]
SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(),
    st.floats(),
    st.sampled_from(BAD_NUMBERS),
    st.text(max_size=12),
    st.sampled_from(KEYS),
)
VALUES = st.recursive(
    SCALARS, lambda inner: st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3), max_leaves=6
)


def _at(data, loc):
    for part in loc:
        data = data[part]
    return data


def _mutate_data(draw, data):
    """Replace a value (any type, or a bad number), delete a key or item, or add a key."""
    op = draw(st.sampled_from(["replace", "number", "delete", "add"]))
    locs = [loc for loc, _ in walk(data)]
    if op in ("replace", "number", "delete"):
        inner = [loc for loc in locs if loc]
        if op == "number":  # a bad number where a number is: the likeliest slip to pass unseen
            numeric = [loc for loc in inner if isinstance(_at(data, loc), (int, float)) and not isinstance(_at(data, loc), bool)]
            inner = numeric or inner
        loc = draw(st.sampled_from(inner))
        parent = _at(data, loc[:-1])
        if op == "delete":
            del parent[loc[-1]]
        else:
            parent[loc[-1]] = draw(VALUES if op == "replace" else st.sampled_from(BAD_NUMBERS))
    else:
        mappings = [loc for loc in locs if isinstance(_at(data, loc), dict)]
        target = _at(data, draw(st.sampled_from(mappings)))
        target[draw(st.sampled_from(KEYS) | st.text(min_size=1, max_size=12))] = draw(VALUES)


def _mutate_text(draw, text):
    """Duplicate a key's line, or truncate the text."""
    if draw(st.booleans()):
        lines = text.splitlines(keepends=True)
        keyed = [i for i, line in enumerate(lines) if re.match(r"^\s*[A-Za-z_][\w]*:", line)]
        if keyed:
            i = draw(st.sampled_from(keyed))
            lines.insert(draw(st.integers(i + 1, len(lines))), lines[i])
        return "".join(lines)
    return text[: draw(st.integers(0, len(text)))]


@st.composite
def mutated(draw, sources: dict[str, str]) -> tuple[str, str]:
    name = draw(st.sampled_from(sorted(sources)))
    text = sources[name]
    structural = draw(st.integers(0, 2))
    if structural:
        data = yaml.safe_load(text)
        for _ in range(structural):
            _mutate_data(draw, data)
        text = yaml.safe_dump(data, sort_keys=False)
    if not structural or draw(st.integers(0, 3)) == 0:
        text = _mutate_text(draw, text)
    return name, text


def _check_problems(problems, shown: str, text: str):
    assert problems
    n_lines = text.count("\n") + 1
    for p in problems:
        line = str(p)
        assert p.file == shown and line.startswith(f"{shown}:"), line
        assert len(line.splitlines()) == 1, line
        assert p.line is None or 1 <= p.line <= n_lines, line


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("fuzz")


FUZZ = settings(max_examples=200, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])


@FUZZ
@given(case=mutated(TASKS))
def test_mutated_task_is_valid_or_one_line_per_problem(folder, case):
    name, text = case
    path = folder / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    try:
        spec = load_task(path)
    except SpecError as e:
        _check_problems(e.problems, str(path), text)
        assert str(e).splitlines() == [str(p) for p in e.problems]
    else:
        # a task that loads is usable: every number finite and within metres / radians / kg
        assert spec.name == name
        assert all(math.isfinite(x) and abs(x) <= 1e6 for x in _numbers(spec)), spec


@settings(FUZZ, max_examples=100)
@given(case=mutated(RECIPES))
def test_mutated_recipe_is_valid_or_one_line_per_problem(folder, case):
    name, text = case
    path = folder / f"{name}.yaml"
    path.write_text(text, encoding="utf-8")
    try:
        load_recipe(path)
    except RecipeError as e:
        _check_problems(e.problems, str(path), text)
        assert str(e).splitlines() == [str(p) for p in e.problems]
