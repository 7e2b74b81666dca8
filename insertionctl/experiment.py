"""Experiments (`experiments/*.yaml`): a study of the paper's kind, written as arms of `run`.

An experiment names its tasks, a base recipe and the edits that make each arm: a list of
named arms, a sweep of one recipe field, or both (every arm at every sweep value), on every
task and training seed. Each arm is an ordinary `run` of one recipe, in its own folder, so it
has the same stage keys, cache and resume; `--small` swaps in the experiment's small version
(fewer sweep values, fewer trials, a shorter schedule) that proves the expansion and report.

    OUT/ARM/TASK/seedS/   one arm's run (ARM: the arm's label, then FIELD-VALUE of a sweep)

Edits are recipe fragments, merged into the base recipe's YAML and validated as a recipe
file is; a problem names the experiment file's line that made it.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator

from insertionctl.errors import ProblemsError
from insertionctl.learn.recipe import Recipe, RecipeDoc, recipe_from_doc, resolve_recipe
from insertionctl.spec import document

EXPERIMENTS_DIR = Path(__file__).resolve().parent / "shipped" / "experiments"  # `experiments/` links here
SLUG = r"^[a-z0-9][a-z0-9_.-]*$"


class ExperimentError(ProblemsError):
    """An experiment file's problems, or a name that resolves to nothing."""


class _Doc(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


def _distinct_values(values: list | None) -> list | None:
    if values and len({repr(v) for v in values}) != len(values):
        raise ValueError("repeats a value")
    return values


class ArmDoc(_Doc):
    label: str = Field(pattern=SLUG, description="The arm's name in folders, tables and plots.")
    task: str | None = Field(None, min_length=1, description="The task file this arm runs instead, with {task} for "
                                                               "the experiment's task name, e.g. "
                                                               "bench/tasks/lighting_data/{task}.yaml.")
    edits: dict[str, Any] = Field(default_factory=dict, description="Recipe fields this arm changes (a recipe "
                                                                     "fragment).")
    conditions: list[str] | None = Field(None, description="Labels of the experiment's conditions this arm's network "
                                                           "is also evaluated under (default: all of them).")


class ConditionDoc(_Doc):
    label: str = Field(pattern=SLUG, description="The condition's name in folders (eval/POLICY@LABEL) and tables.")
    task: str = Field(min_length=1, description="The task file whose evaluation section sets the condition, with "
                                                "{task} for the task's name, e.g. bench/tasks/lighting/{task}.yaml.")


class SweepDoc(_Doc):
    field: str = Field(pattern=r"^[a-z_]+(\.[a-z_]+)+$", description="The recipe field swept, dotted, e.g. "
                                                                      "collect.iterations.")
    values: list[int | float | str | bool] = Field(min_length=1, description="Its values, one run each.")
    label: str = Field("", description="The plot's x-axis label (default: the field).")

    _distinct = field_validator("values")(classmethod(lambda cls, v: _distinct_values(v)))


class SmallDoc(_Doc):
    values: list[int | float | str | bool] | None = Field(None, min_length=1, description="The sweep's values in the "
                                                                                            "small version.")
    trials: int = Field(5, ge=1, description="Trials per evaluation in the small version.")
    edits: dict[str, Any] = Field(default_factory=dict, description="Recipe fields every arm changes in the small "
                                                                     "version (a shorter schedule).")

    _distinct = field_validator("values")(classmethod(lambda cls, v: _distinct_values(v)))


class ExperimentDoc(_Doc):
    name: str = Field(pattern=SLUG, description="Experiment name, as `insertionctl experiment NAME` takes it.")
    description: str = Field("", description="What the experiment measures, for people.")
    paper: str = Field("", description="What the paper reports for it, shown beside the results.")
    tasks: list[str] = Field(min_length=1, description="Task names or files; every arm runs on each.")
    recipe: str = Field("default", min_length=1, description="The base recipe every arm edits.")
    seeds: list[int] = Field(default_factory=lambda: [0], min_length=1, description="Training seeds (run --seeds).")
    edits: dict[str, Any] = Field(default_factory=dict, description="Recipe fields every arm changes.")
    arms: list[ArmDoc] = Field(default_factory=list, description="Named arms (default: one, the base recipe).")
    sweep: SweepDoc | None = Field(None, description="One recipe field swept over values, in every arm.")
    conditions: list[ConditionDoc] = Field(default_factory=list, description="Evaluations of every arm's learned "
                                                                             "policies under other task files' "
                                                                             "evaluation sections, e.g. a scene "
                                                                             "variation the network was not trained "
                                                                             "with.")
    small: SmallDoc = Field(default_factory=SmallDoc, description="The small version (--small), for CI.")

    @field_validator("arms")
    @classmethod
    def _distinct_labels(cls, arms: list[ArmDoc]) -> list[ArmDoc]:
        _distinct_labels_of(arms)
        return arms

    _distinct_conditions = field_validator("conditions")(classmethod(lambda cls, v: _distinct_labels_of(v)))


def _distinct_labels_of(items: list) -> list:
    labels = [a.label for a in items]
    if len(set(labels)) != len(labels):
        raise ValueError(f"label {next(x for x in labels if labels.count(x) > 1)!r} is given twice")
    return items


@dataclass(frozen=True)
class Arm:
    """One arm on one task: the recipe it runs and where."""

    label: str  # folder name: arm label and/or FIELD-VALUE
    arm: str  # the arm's own label ("" without named arms)
    value: Any  # the sweep value (None without a sweep)
    task: str  # the task name or file it runs
    base_task: str  # the experiment's task it stands for (`task` unless the arm names its own file)
    recipe: Recipe
    folder: Path  # OUT/LABEL: `run --out`
    conditions: tuple[tuple[str, str], ...] = ()  # (label, task file) its network is also evaluated under


@dataclass(frozen=True)
class Experiment:
    name: str
    description: str
    paper: str
    source: Path
    tasks: tuple[str, ...]
    sweep_field: str | None
    sweep_label: str
    seeds: tuple[int, ...]
    arms: tuple[Arm, ...]
    small: bool


def stray_folders(exp: Experiment) -> list[Path]:
    """Folders beside the arms' that hold runs but that no arm of `exp` names: what an arm left
    behind when it was renamed or removed, whose results the report no longer shows."""
    labels = {a.folder for a in exp.arms}
    out = []
    for parent in sorted({a.folder.parent for a in exp.arms}):
        if parent.is_dir():
            out += [f for f in sorted(parent.iterdir())
                    if f.is_dir() and f not in labels and any(f.glob("*/seed*/*/stage*.json"))]
    return out


def resolve_experiment(name_or_path: str | Path) -> Path:
    return document.resolve_file(name_or_path, "experiment", "experiments", EXPERIMENTS_DIR, ExperimentError)


def list_experiments() -> list[Path]:
    return sorted(EXPERIMENTS_DIR.glob("*.yaml"))


def _merge(base: dict, edits: dict, where: document.Loc, origin: dict, at: document.Loc = ()) -> dict:
    """`base` with `edits` merged in (mappings merge, anything else replaces); `origin` gets
    the experiment-file location of every field set."""
    out = dict(base)
    for k, v in edits.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v, (*where, k), origin, (*at, k))
        else:
            out[k] = copy.deepcopy(v)
            origin[(*at, k)] = (*where, k)
    return out


def _dotted(field: str, value: Any) -> dict:
    head, _, rest = field.partition(".")
    return {head: _dotted(rest, value) if rest else value}


def _value_label(field: str, value: Any) -> str:
    text = str(value).lower() if isinstance(value, bool) else str(value)
    return f"{field.rsplit('.', 1)[-1]}-{text}"


def load_experiment(path: str | Path, small: bool = False, out: Path | None = None) -> Experiment:
    """Read an experiment and build every arm's recipe. Raises `ExperimentError`, one
    `file:line: field.path: reason` line per problem (a recipe problem at the edit that made it)."""
    path = Path(path)
    doc, problems, lines, shown = document.read_document(path, ExperimentDoc, "experiment", ExperimentError)
    if doc is not None and doc.small.values is not None and doc.sweep is None:
        problems.append(document.problem(shown, lines, ("small", "values"), "needs a sweep to take values of"))
    known = [c.label for c in doc.conditions] if doc is not None else []
    for i, arm in enumerate(doc.arms if doc is not None else []):
        for j, label in enumerate(arm.conditions or []):
            if label not in known:
                problems.append(document.problem(shown, lines, ("arms", i, "conditions", j),
                                                 f"no condition {label!r} (conditions: {', '.join(known) or 'none'})"))
    if problems:
        raise ExperimentError("\n".join(str(p) for p in sorted(problems, key=lambda p: p.line or 0)), problems)
    try:
        base_path = resolve_recipe(doc.recipe)
        base_shown = document.display(base_path)
        base, _, _ = document.parse_yaml(document.read_text(base_path, base_shown, "recipe file"), base_shown)
    except ProblemsError as e:
        p = document.problem(shown, lines, ("recipe",), str(e))
        raise ExperimentError(str(p), [p]) from None
    out = Path(out) if out is not None else Path("runs") / "experiments" / (doc.name + ("-small" if small else ""))
    sweep = doc.sweep
    values = [None] if sweep is None else (doc.small.values if small and doc.small.values else sweep.values)
    named = doc.arms or [ArmDoc(label="base")]
    arms, problems = [], []
    for task in doc.tasks:
        name = Path(task).stem if task.endswith((".yaml", ".yml")) else task  # a task given as a file: its name
        for i, arm in enumerate(named):
            for j, value in enumerate(values):
                label, recipe_doc, errors = _arm_recipe(doc, base, i, arm, j, value, small, shown, lines)
                problems += errors
                if recipe_doc is None:
                    continue
                recipe = recipe_from_doc(recipe_doc, f"{shown} ({label})")
                task_path = arm.task.replace("{task}", name) if arm.task else task
                chosen = [c for c in doc.conditions if arm.conditions is None or c.label in arm.conditions]
                conditions = tuple((c.label, c.task.replace("{task}", name)) for c in chosen)
                arms.append(Arm(label, arm.label if doc.arms else "", value, task_path, task, recipe, out / label,
                                conditions))
    if problems:
        unique = list(dict.fromkeys(problems))
        raise ExperimentError("\n".join(str(p) for p in unique), unique)
    return Experiment(doc.name, doc.description, doc.paper, path, tuple(doc.tasks), sweep.field if sweep else None,
                      (sweep.label or sweep.field) if sweep else "", tuple(doc.seeds), tuple(arms), small)


def _arm_recipe(doc: ExperimentDoc, base: dict, i: int, arm: ArmDoc, j: int, value: Any, small: bool, shown: str,
                lines: dict) -> tuple[str, RecipeDoc | None, list]:
    """One arm's folder label and validated recipe (None, with its problems, if it is not valid):
    the base recipe, then the experiment's edits, the arm's, the sweep value and the small
    version's, each later one winning."""
    sweep = doc.sweep
    origin: dict = {}  # recipe field -> the experiment-file location that set it
    keys: dict = {}  # the same, where an unknown field is the sweep's name, not its value
    data = _merge(base, doc.edits, ("edits",), origin)
    data = _merge(data, arm.edits, ("arms", i, "edits") if doc.arms else ("edits",), origin)
    if sweep is not None:
        data = _merge(data, _dotted(sweep.field, value), (), origin)
        field = tuple(sweep.field.split("."))
        origin[field] = ("small", "values", j) if small and doc.small.values else ("sweep", "values", j)
        keys[field] = ("sweep", "field")
    if small:
        data = _merge(data, doc.small.edits, ("small", "edits"), origin)
        data = _merge(data, {"eval": {"trials": doc.small.trials}}, ("small",), origin)
    parts = ([arm.label] if doc.arms else []) + ([_value_label(sweep.field, value)] if sweep else [])
    label = "_".join(parts) or "base"
    data["name"] = f"{doc.name}:{label}"
    recipe_doc, errors = _validated(data, origin, keys, shown, lines)
    return label, recipe_doc, errors


def _validated(data: dict, origin: dict, keys: dict, shown: str, lines: dict) -> tuple[RecipeDoc | None, list]:
    """The merged recipe, validated; each problem placed at the experiment-file edit whose
    field it concerns (the longest matching prefix), else at the edits."""
    from pydantic import ValidationError

    try:
        return RecipeDoc.model_validate(data), []
    except ValidationError as e:
        errors = e.errors()
    problems = []
    for err in errors:
        loc, message = document.explain(err, RecipeDoc)
        if err["type"] == "extra_forbidden" and loc in keys:
            origin = {**origin, loc: keys[loc]}
        # the edit that set this field or a section above it, else the first edit inside the section
        at = next((origin[loc[:n]] for n in range(len(loc), 0, -1) if loc[:n] in origin), None) or \
            next((where for field, where in origin.items() if field[:len(loc)] == loc), ("edits",))
        problems.append(document.problem(shown, lines, at, f"recipe {document.format_path(loc)}: {message}"))
    return None, problems

