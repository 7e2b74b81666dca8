"""Benchmark records: the small files of benchmark runs, kept where git can hold them.

The whole benchmark takes longer than one sitting, and run folders (datasets, checkpoints)
are too big to commit. So each session's runs leave their records in one folder that grows
(`bench/benchmark.py --records DIR`):

    DIR/records.json                   {"runs": the folder `run --out` was given}
    DIR/TASK/seedS/eval/POLICY/        summary.json, trials.jsonl, stage.json, recipe.json, resolved_spec.json
    DIR/TASK/seedS/train/              validation.json, stage.json
    DIR/TASK/seedS/collect/            stage.json

`insertionctl report DIR` reads it as it reads the run folders. Every stage.json names the
code that made it (`code_version`), and the report's provenance table shows it beside each
row, so rows measured at different commits are told apart.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

from insertionctl.files import BadInput, write_atomic, write_json
from insertionctl.layout import RunLayout

MARKER = "records.json"
EVAL_FILES = ("summary.json", "trials.jsonl", "stage.json", "recipe.json", "resolved_spec.json")
TRAIN_FILES = ("validation.json", "stage.json")
COLLECT_FILES = ("stage.json",)


def made_in(root: Path) -> str | None:
    """The `run --out` folder a records folder's runs were made in; None for run folders."""
    f = Path(root) / MARKER
    if not f.is_file():
        return None
    try:
        return str(json.loads(f.read_text())["runs"])
    except (ValueError, KeyError, TypeError):
        raise BadInput(f"{f}: not a records marker (no runs)") from None


def keep(runs: list, root: Path, records: Path, runs_shown: str) -> list[Path]:
    """Copy the records of benchmark `runs` (`benchmark.Run`s under `root`) into `records`.
    A task, seed and policy already there is replaced by the newer run's; the rest stay.
    Returns the folders written."""
    records = Path(records)
    write_json(records / MARKER, {"runs": runs_shown})
    written = []
    for folder in sorted({r.folder for r in runs}):
        dest = records / Path(folder).relative_to(root)
        src, to = RunLayout(folder), RunLayout(dest)
        _copy(src.collect, to.collect, COLLECT_FILES)
        _copy(src.train, to.train, TRAIN_FILES)
        for r in (r for r in runs if r.folder == folder):
            # a whole policy folder at once: a rerun's files never sit beside an older run's
            shutil.rmtree(to.eval(r.policy), ignore_errors=True)
            _copy(src.eval(r.policy), to.eval(r.policy), EVAL_FILES)
        written.append(dest)
    return written


def _copy(src: Path, dest: Path, names: tuple[str, ...]) -> None:
    for name in names:
        if (src / name).is_file():
            write_atomic(dest / name, (src / name).read_bytes())


def stage_record(folder: Path) -> dict | None:
    """A stage folder's stage.json, None where it has none or it cannot be read: the
    provenance table then says it does not know, and the report goes on."""
    try:
        d = json.loads((Path(folder) / "stage.json").read_text())
    except (OSError, ValueError):
        return None
    return d if isinstance(d, dict) else None


def commit_label(stage: dict | None) -> str:
    """Short commit of the code that made a stage, "+edits" where its tracked files differed;
    "A..B" where the checkout moved from A to B while the stage ran."""
    start = _short((stage or {}).get("code"))
    end = (stage or {}).get("code_at_end")
    return f"{start}..{_short(end)}" if end and start != "-" and _short(end) != start else start


def _short(code) -> str:
    commit = code.get("commit") if isinstance(code, dict) else None
    if not commit:
        return "-"
    return commit[:7] + ("+edits" if code.get("dirty") else "")


def seconds(stage: dict | None) -> float | None:
    s = (stage or {}).get("seconds")
    return float(s) if isinstance(s, (int, float)) else None


def copied(stage: dict | None) -> bool:
    """Whether `run` copied this stage from another seed's folder (its seconds are the source's)."""
    return bool((stage or {}).get("copied_from"))
