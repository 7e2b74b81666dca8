"""Writing outputs atomically: a reader never sees half a file, a crash never leaves one."""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from pathlib import Path

from insertionctl.errors import EXIT_BUSY, InsertionctlError

LOCK_NAME = ".insertionctl.lock"


class FolderBusy(InsertionctlError, RuntimeError):
    """Another process holds the folder's lock."""

    exit_code = EXIT_BUSY


class BadInput(InsertionctlError, ValueError):
    """A problem with what the user gave (an option, a setting, a folder's contents), not a bug:
    the message is one line naming the file or option and the reason, and the CLI prints it
    and exits 2. Any other exception is a bug and keeps its traceback. (A ValueError, so
    callers that caught ValueError before still catch it.)"""


def check_out_folder(path: Path, option: str = "--out") -> None:
    """Refuse an output folder that cannot be one: an existing file, or one below a file.
    Checked before any work, so a refused command has written nothing."""
    path = Path(path)
    for p in (path, *path.parents):
        if p.exists():
            if not p.is_dir():
                raise BadInput(f"{path}: {option}: is a file, not a folder" if p == path else
                               f"{path}: {option}: cannot be a folder, {p} is a file")
            return


def check_out_file(path: Path, option: str = "--out") -> None:
    """Refuse an output file that is an existing folder, or lies below an existing file."""
    path = Path(path)
    if path.is_dir():
        raise BadInput(f"{path}: {option}: is a folder, not a file")
    check_out_folder(path.parent, option)


def json_safe(obj):
    """`obj` with every non-finite float (NaN, +-inf) as None, so it writes as strict JSON
    (`null`; `NaN` is not JSON and strict parsers reject it). Tuples become lists."""
    if isinstance(obj, float):  # numpy's float64 too
        return float(obj) if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    return obj


def dumps_json(obj, **kwargs) -> str:
    """Strict JSON: non-finite floats written as null (see `json_safe`)."""
    return json.dumps(json_safe(obj), allow_nan=False, **kwargs)


def artifact_file(path: Path, name: str) -> Path:
    """`path` itself, or `path / name` when `path` is a stage's folder (e.g. runs/usb/train)."""
    path = Path(path)
    return path / name if path.is_dir() else path


def write_atomic(path: Path, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_json(path: Path, obj) -> None:
    """Strict JSON (NaN and infinities as null), atomically."""
    write_atomic(path, (dumps_json(obj, indent=2) + "\n").encode())


def write_jsonl(path: Path, rows) -> None:
    """One strict JSON object per line (NaN and infinities as null), atomically."""
    write_atomic(path, "".join(dumps_json(r) + "\n" for r in rows).encode())


def write_png(path: Path, image) -> None:
    """`image`: H x W x 3 uint8 array."""
    import io

    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    write_atomic(path, buf.getvalue())


def write_figure(path: Path, fig, dpi: int = 100) -> Path:
    """Save a matplotlib figure as PNG atomically and close it."""
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    write_atomic(Path(path), buf.getvalue())
    return Path(path)


@contextlib.contextmanager
def folder_lock(folder: Path):
    """Hold `folder` for one writer. Collection, training and evaluation resume into their
    folder, so a second process writing the same one would interleave or delete the first's
    rows. Raises `FolderBusy` at once instead of waiting. The lock is the kernel's (flock), so
    a killed holder frees it."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock rather than no tool
        yield
        return
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    f = open(folder / LOCK_NAME, "a+", encoding="utf-8")
    try:
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            holder = f.read().strip() or "?"
            raise FolderBusy(f"{folder}: another insertionctl process (pid {holder}) is writing this folder; "
                             "wait for it to finish or choose another --out") from None
        f.seek(0)
        f.truncate()
        f.write(f"{os.getpid()}\n")
        f.flush()
        yield
    finally:
        f.close()
