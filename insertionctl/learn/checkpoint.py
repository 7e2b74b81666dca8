"""Checkpoints: one file, written atomically, loaded with `weights_only=True` (no pickled code).

A checkpoint carries everything a policy or a resumed training needs: model and optimiser
state, step, the recipe, the model config, label normalisation, and the fingerprints of the
datasets and specs it was trained on.
"""

from __future__ import annotations

import io
import pickle
import zipfile
from pathlib import Path

import torch

from insertionctl.files import artifact_file, write_atomic

FORMAT = "insertionctl-checkpoint"
VERSION = 1


class CheckpointError(Exception):
    """A file that is not a loadable checkpoint; the message names it and says why."""


def save_checkpoint(path: Path, payload: dict) -> None:
    buf = io.BytesIO()
    torch.save({"format": FORMAT, "version": VERSION, **payload}, buf)
    write_atomic(Path(path), buf.getvalue())


def load_checkpoint(path: Path, map_location="cpu") -> dict:
    path = artifact_file(path, "checkpoint.pt")
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        data = torch.load(path, map_location=map_location, weights_only=True)
    except (RuntimeError, pickle.UnpicklingError, zipfile.BadZipFile, EOFError, ValueError, OSError, AttributeError) as exc:
        first = " ".join(str(exc).split())[:160]
        raise CheckpointError(f"{path}: not a readable checkpoint ({type(exc).__name__}: {first})") from None
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not an insertionctl checkpoint (no format={FORMAT!r})")
    if data.get("version") != VERSION:
        raise CheckpointError(f"{path}: checkpoint version {data.get('version')} is not {VERSION}")
    for key in ("model", "model_config", "normalization", "recipe", "step", "datasets"):
        if key not in data:
            raise CheckpointError(f"{path}: checkpoint lacks {key!r}")
    return data
