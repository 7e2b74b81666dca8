"""What every `insertionctl` command shares: the consoles, the exit codes, and how bad input is reported."""

from __future__ import annotations

from typing import NoReturn

import typer
from rich.console import Console

from insertionctl.errors import EXIT_BAD_INPUT as EXIT_SPEC  # the commands' name for it
from insertionctl.errors import EXIT_BUSY, EXIT_INTERRUPTED, EXIT_UNAVAILABLE, InsertionctlError

__all__ = ["EXIT_SPEC", "EXIT_BUSY", "EXIT_INTERRUPTED", "EXIT_UNAVAILABLE", "InsertionctlError", "out", "err",
           "print_problems", "bad", "fail", "executor_or_exit", "connect_or_exit"]

# soft_wrap keeps every problem on one line; markup/highlight off so `holes[0]` prints as is.
out = Console(soft_wrap=True, markup=False, highlight=False)
err = Console(stderr=True, soft_wrap=True, markup=False, highlight=False)


def print_problems(error) -> None:
    """A SpecError, RecipeError or CellError: one line per problem on stderr."""
    problems = getattr(error, "problems", None) or [str(error)]
    for problem in problems:
        err.print(str(problem), style="red")


def fail(error: InsertionctlError) -> NoReturn:
    """A user-facing error: its line(s) on stderr, and its own exit status."""
    print_problems(error)
    raise typer.Exit(error.exit_code)


def bad(message: str) -> NoReturn:
    """Bad input: its one line on stderr, exit 2 (before anything is written)."""
    err.print(message, style="red")
    raise typer.Exit(EXIT_SPEC)


EXECUTOR_HELP = "local: worker processes on this machine; ray: a Ray cluster (needs pip install -e '.\\[ray]')."
RAY_ADDRESS_HELP = "With --executor ray: the cluster to join (default: $RAY_ADDRESS, else a local Ray instance starts)."
WORKERS_HELP = "Workers, each with its own simulation (default: {local} with --executor local, one per cluster CPU " \
               "with ray)."


def executor_or_exit(kind: str | None, workers: int | None, address: str | None, local_default: int | None = 1):
    """The `executor.Executor` the options ask for, or the one-line reason it cannot be (exit 2).
    `local_default` None leaves a local worker count unset (`run`: the recipe's)."""
    from insertionctl.executor import make_executor

    try:
        ex = make_executor(kind, workers, address)
    except InsertionctlError as e:
        bad(str(e))
    if not ex.is_ray and workers is None:
        ex = make_executor("local", local_default)
    return ex


def connect_or_exit(executor) -> None:
    """Join (or start) the Ray cluster before anything is written; exit 69 if it cannot be."""
    if not executor.is_ray:
        return
    from insertionctl.executor.ray_cluster import connect

    try:
        connect(executor)
    except InsertionctlError as e:
        fail(e)
