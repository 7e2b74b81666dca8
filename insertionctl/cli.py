"""`insertionctl` command line: thin wrappers that parse arguments, call one function, print.

Spec problems are printed one per line (`file:line: path: message`) on stderr with exit
status 2, never as a traceback.
"""

from __future__ import annotations

import json
from pathlib import Path

import typer
from rich.console import Console

from insertionctl.spec import SpecError, TaskSpec, list_tasks, load_task, resolve_task
from insertionctl.spec.schema import json_schema
from insertionctl.units import to_mm

EXIT_SPEC = 2

app = typer.Typer(
    help="InsertionNet 2.0 in simulation, driven by YAML task files.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_show_locals=False,
)
# soft_wrap keeps every problem on one line; markup/highlight off so `holes[0]` prints as is.
out = Console(soft_wrap=True, markup=False, highlight=False)
err = Console(stderr=True, soft_wrap=True, markup=False, highlight=False)


def _print_problems(error: SpecError) -> None:
    for problem in error.problems:
        err.print(str(problem), style="red")


def _load_or_exit(task: str) -> TaskSpec:
    """Resolve `task` (a name or a path) and load it; on problems print them and exit 2."""
    try:
        return load_task(resolve_task(task))
    except SpecError as e:
        _print_problems(e)
        raise typer.Exit(EXIT_SPEC) from None


def _summary(spec: TaskSpec) -> str:
    holes = spec.socket.holes
    kinds = ", ".join(dict.fromkeys(h.profile.kind for h in holes))
    text = f"{spec.name}: {len(holes)} hole{'s' if len(holes) != 1 else ''}, {kinds}, clearance {to_mm(spec.plug.clearance):.2f} mm"
    if len(spec.steps) > 1:
        text += f", {len(spec.steps)} steps"
    return text


def _first_sentence(text: str) -> str:
    head, dot, _ = " ".join(text.split()).partition(". ")
    return head + ("." if dot else "")


@app.command()
def validate(paths: list[str] = typer.Argument(..., metavar="PATH...", help="Task files or task names.")) -> None:
    """Check task files; print one line per problem and exit 2 if any file has problems."""
    failed = False
    for given in paths:
        try:
            path = resolve_task(given)
            spec = load_task(path)
        except SpecError as e:
            _print_problems(e)
            failed = True
            continue
        out.print(f"ok  {spec.source}  ({_summary(spec)})", style="green")
    if failed:
        raise typer.Exit(EXIT_SPEC)


@app.command()
def schema(output: Path = typer.Option(None, "--out", help="Write the schema to this file instead of stdout.")) -> None:
    """Print the JSON schema of a task file (for editor completion and checking)."""
    text = json.dumps(json_schema(), indent=2)
    if output is None:
        print(text)
    else:
        output.write_text(text + "\n", encoding="utf-8")
        out.print(f"wrote {output}")


@app.command()
def tasks() -> None:
    """List the shipped tasks: name, profile kinds, clearance, steps, summary."""
    failed = False
    for path in list_tasks():
        try:
            spec = load_task(path)
        except SpecError as e:
            _print_problems(e)
            failed = True
            continue
        kinds = ",".join(dict.fromkeys(h.profile.kind for h in spec.socket.holes))
        steps = "+".join(s.kind for s in spec.steps)
        out.print(
            f"{spec.name:<12} {kinds:<18} {to_mm(spec.plug.clearance):.2f} mm  {steps:<22} {_first_sentence(spec.description)}"
        )
    if failed:
        raise typer.Exit(EXIT_SPEC)
