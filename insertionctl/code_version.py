"""Which code made a stage: the package version and, from a git checkout, its commit. A
benchmark measured over several sessions keeps each row's commit beside it, so a row from
older code can be told apart from a fresh one."""

from __future__ import annotations

import subprocess
from pathlib import Path

from insertionctl import __version__

PACKAGE = Path(__file__).resolve().parent


def _git(*args: str) -> str | None:
    try:
        r = subprocess.run(["git", "-C", str(PACKAGE), *args], capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout.strip() if r.returncode == 0 else None


def code_version() -> dict:
    """{"version", "commit", "dirty"}: commit and dirty are None outside a git checkout (an
    installed wheel). Dirty means tracked files of the package differ from the commit, so the
    commit alone does not say what ran. Read afresh at each call: a long run's stages may start
    from different commits of an editable checkout."""
    commit = _git("rev-parse", "HEAD")
    changed = _git("status", "--porcelain", "--untracked-files=no", "--", ".") if commit else None
    return {"version": __version__, "commit": commit, "dirty": None if changed is None else bool(changed)}
