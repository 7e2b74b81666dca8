"""Recipes read through the task files' machinery: strict types, no duplicate keys, finite
numbers, and `file:line: field.path: reason`, one line per problem, in a `RecipeError`."""

from __future__ import annotations

import pytest

from insertionctl.learn.recipe import RecipeError, load_recipe, resolve_recipe


def _error_lines(tmp_path, monkeypatch, text: str) -> list[str]:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "r.yaml").write_text(text, encoding="utf-8")
    with pytest.raises(RecipeError) as info:
        load_recipe("r.yaml")
    lines = str(info.value).splitlines()
    assert lines == [str(p) for p in info.value.problems]
    return lines


# (case, recipe text, the exact lines printed)
CASES = [
    ("string for a count", 'name: r\ntrain: {steps: "600"}\n', ["r.yaml:2: train.steps: must be a whole number (got '600')"]),
    ("bool for a count", "name: r\ntrain: {steps: true}\n", ["r.yaml:2: train.steps: must be a whole number (got true)"]),
    ("float for a count", "name: r\ntrain: {steps: 600.0}\n", ["r.yaml:2: train.steps: must be a whole number (got 600)"]),
    ("string for a rate", 'name: r\ntrain: {lr: "1e-3"}\n', ["r.yaml:2: train.lr: must be a number (got '1e-3')"]),
    ("string for a switch", 'name: r\nhold_out: "yes"\n', ["r.yaml:2: hold_out: must be true or false (got 'yes')"]),
    ("number for a name", "name: 7\n", ["r.yaml:1: name: must be a string (got 7)"]),
    ("inf rate", "name: r\ntrain: {lr: .inf}\n", ["r.yaml:2: train.lr: must be a finite number (got .inf)"]),
    ("nan weight", "name: r\ntrain:\n  loss_weights:\n    delta: .nan\n", ["r.yaml:4: train.loss_weights.delta: must be a finite number (got .nan)"]),
    ("-inf decay", "name: r\ntrain: {weight_decay: -.inf}\n", ["r.yaml:2: train.weight_decay: must be a finite number (got -.inf)"]),
    ("duplicate key", "name: r\ntrain:\n  steps: 3\n  steps: 4\n", ["r.yaml:4: train.steps: duplicate key (first at line 3)"]),
    ("duplicate section", "name: r\ntrain: {steps: 3}\ntrain: {steps: 4}\n", ["r.yaml:3: train: duplicate key (first at line 2)"]),
    ("negative seed", "name: r\neval:\n  seed: -1\n", ["r.yaml:3: eval.seed: must be >= 0 (got -1)"]),
    ("absurd rate", "name: r\ntrain: {lr: 1e30}\n", ["r.yaml:2: train.lr: must be <= 1 (got 1e+30)"]),
    ("section not a mapping", "name: r\ntrain: [1, 2]\n", ["r.yaml:2: train: must be a mapping (got a list)"]),
    ("not a mapping", "- a\n", ["r.yaml:1: a recipe file must be a YAML mapping (got a list)"]),
    ("hint from the section", "name: r\ncollect: {image_sise: 32}\n", ["r.yaml:2: collect.image_sise: unknown key (did you mean 'image_size'?)"]),
    # `steps` is a key of train, not of eval: no hint pointing elsewhere
    ("no hint from elsewhere", "name: r\neval: {step: 3}\n", ["r.yaml:2: eval.step: unknown key"]),
    ("policy", "name: r\neval:\n  policies: [delta, delt]\n", [
        "r.yaml:3: eval.policies[1]: must be 'default', 'oracle', 'straight', 'spiral', 'delta' or 'relation' (got 'delt')"]),
    ("syntax", "name: r\ntrain: {steps: 3\n", ["r.yaml:3: YAML syntax error: expected ',' or '}', but got '<stream end>'"]),
    (
        "every problem, in line order",
        "name: r\ntrain:\n  steps: true\n  lr: .nan\ncollect:\n  workerz: 2\nname: r\n",
        [
            "r.yaml:3: train.steps: must be a whole number (got true)",
            "r.yaml:4: train.lr: must be a finite number (got .nan)",
            "r.yaml:6: collect.workerz: unknown key (did you mean 'workers'?)",
            "r.yaml:7: name: duplicate key (first at line 1)",
        ],
    ),
]


@pytest.mark.parametrize(("text", "expected"), [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_bad_recipe_lines(tmp_path, monkeypatch, text, expected):
    assert _error_lines(tmp_path, monkeypatch, text) == expected


def test_yaml_1_2_floats_and_ints_for_floats_still_load(tmp_path):
    path = tmp_path / "r.yaml"
    path.write_text("name: r\ntrain: {lr: 1e-3, weight_decay: 0, momentum: 1}\n", encoding="utf-8")
    t = load_recipe(path).train
    assert (t.lr, t.weight_decay, t.momentum) == (1e-3, 0.0, 1.0)


def test_a_directory_is_not_a_recipe(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "recipes").mkdir()
    for given in ("recipes", "recipes/"):
        with pytest.raises(RecipeError) as info:
            resolve_recipe(given)
        assert str(info.value) == f"{given}: is a directory, not a recipe file"
    with pytest.raises(RecipeError) as info:
        load_recipe(tmp_path / "recipes")
    assert str(info.value) == "recipes: is a directory, not a recipe file"
