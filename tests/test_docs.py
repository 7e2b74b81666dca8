"""The docs say what the code does: generated blocks match their sources, every link leads
somewhere, the reference pages name every field the loaders accept, and the README's set-up
commands are the ones CI and a newcomer run."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from insertionctl import reference

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def _fields(schema: dict) -> set[str]:
    names = set(schema.get("properties", {}))
    for d in schema.get("$defs", {}).values():
        names |= set(d.get("properties", {}))
    return names


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_generated_blocks_are_up_to_date(page):
    text = page.read_text(encoding="utf-8")
    assert reference.refresh(text, ROOT) == text, \
        f"{page.name} is stale: run `python -m insertionctl.reference README.md docs/*.md`"


def test_task_reference_lists_every_field_with_its_default():
    text = (ROOT / "docs" / "tasks.md").read_text(encoding="utf-8")
    assert "BEGIN GENERATED: task fields" in text
    for name in _fields(reference.schema_of("task")):
        assert f"| `{name}` |" in text, name
    assert "| `chamfer_mm` | number (≥ 0, ≤ 2) | `0.5` |" in text


def test_the_renderer_follows_the_schema():
    """A field added to a model shows up in the rendered reference, with type and range."""
    from pydantic import Field

    from insertionctl.spec import schema

    class Probe(schema._Doc):
        width_mm: schema.PositiveLength = Field(3.0, description="A probe field (mm).")
        parts: list[schema.LobeDoc] = Field([], max_length=4, description="Probe parts.")

    r = reference._Renderer(Probe.model_json_schema())
    text = "\n".join(r.table("", Probe.model_json_schema()))
    assert "| `width_mm` | number (> 0, ≤ 5000) | `3.0` | A probe field (mm). |" in text
    assert "list of [`parts[]`](#parts), at most 4" in text
    assert [p for p, _ in r.sections] == ["parts[]"]


@pytest.mark.parametrize("kind,page", [("recipe", "recipes.md"), ("cell", "cells.md"), ("experiment", "experiments.md")])
def test_reference_pages_name_every_field(kind, page):
    text = (ROOT / "docs" / page).read_text(encoding="utf-8")
    missing = sorted(n for n in _fields(reference.schema_of(kind)) if f"`{n}`" not in text)
    assert not missing, f"docs/{page} does not describe {missing}"


def test_readme_headline_is_the_benchmark_report_table():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    block = re.search(r"BEGIN GENERATED: headline \(([^)]+)\) -->\n(.*?)<!-- END", readme, re.S)
    assert block, "README has no generated headline table"
    source = (ROOT / block.group(1)).read_text(encoding="utf-8")
    table = block.group(2)
    assert table.strip() and table == reference.first_table(source)
    assert table.splitlines()[0].startswith("| task |")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_lead_to_files(page):
    text = re.sub(r"```.*?```", "", page.read_text(encoding="utf-8"), flags=re.S)
    broken = []
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        path = (page.parent / target.split("#", 1)[0]).resolve()
        if not path.exists():
            broken.append(target)
    assert not broken, f"{page.name}: {broken}"


def _code_blocks(text: str) -> list[str]:
    return [b.strip() for b in re.findall(r"```\n(.*?)```", text, re.S)]


def test_readme_setup_runs_the_main_job_and_ci_runs_its_test_command():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    setup = readme.split("## Set-up", 1)[1].split("\n## ", 1)[0]
    first, second = _code_blocks(setup)[:2]
    assert first.startswith("python3 -m venv .venv") and "insertionctl run --task" in first
    assert "--recipe quick" in first
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").replace("pip install -q ", "pip install ")
    assert second in ci, "the README's test command is not what .ci/run calls"


def test_no_page_points_to_a_missing_design_doc():
    for page in PAGES:
        assert "DESIGN.md" not in page.read_text(encoding="utf-8"), page.name
    for path in (ROOT / "insertionctl").rglob("*.py"):
        assert "DESIGN.md" not in path.read_text(encoding="utf-8"), path
