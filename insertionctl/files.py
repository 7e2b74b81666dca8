"""Writing outputs atomically: a reader never sees half a file, a crash never leaves one."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from pathlib import Path

LOCK_NAME = ".insertionctl.lock"


class FolderBusy(RuntimeError):
    """Another process holds the folder's lock."""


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
    write_atomic(path, (json.dumps(obj, indent=2) + "\n").encode())


def write_jsonl(path: Path, rows) -> None:
    write_atomic(path, "".join(json.dumps(r) + "\n" for r in rows).encode())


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
    rows (two evals into one folder left 60 rows for 50 trials). Raises `FolderBusy` at once
    instead of waiting. The lock is the kernel's (flock), so a killed holder frees it."""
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
