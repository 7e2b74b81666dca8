"""The task files kept under bench/ (held-out connectors, scene-variation copies) stay loadable
as the schema moves on, and the held-out ones stay out of the shipped task registry."""

from pathlib import Path

import pytest

from insertionctl.spec import list_tasks, load_task

BENCH = Path(__file__).resolve().parents[1] / "bench"
HELDOUT = sorted((BENCH / "heldout").glob("*.yaml"))
VARIANTS = sorted((BENCH / "tasks").rglob("*.yaml"))


@pytest.mark.parametrize("path", HELDOUT + VARIANTS, ids=lambda p: str(p.relative_to(BENCH)))
def test_bench_task_file_loads(path):
    spec = load_task(path)
    assert spec.name, path


@pytest.mark.parametrize("path", HELDOUT, ids=lambda p: p.stem)
def test_heldout_connector_is_not_a_shipped_task(path):
    spec = load_task(path)
    shipped = {p.stem for p in list_tasks()}
    assert spec.name not in shipped, f"{path.name} is held out, but a shipped task has its name"
    assert "heldout" in spec.tags, f"{path.name}: tag it 'heldout' so reports can tell it apart"


def test_there_are_heldout_connectors_of_several_kinds():
    kinds = {h.profile.kind for p in HELDOUT for h in load_task(p).socket.holes}
    assert len(HELDOUT) >= 4 and len(kinds) >= 2, (len(HELDOUT), kinds)
