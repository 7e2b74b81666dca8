"""Checkpoints: one file, written atomically, loaded with `weights_only=True` (no pickled code).

A checkpoint carries everything a policy or a resumed training needs: model and optimiser
state, step, the recipe, the model config, label normalisation, and the fingerprints of the
datasets and specs it was trained on.
"""

from __future__ import annotations

import dataclasses
import io
import pickle
import zipfile
from collections.abc import Mapping
from pathlib import Path

import torch

from insertionctl.errors import InsertionctlError
from insertionctl.files import artifact_file, write_atomic

FORMAT = "insertionctl-checkpoint"
VERSION = 1


class CheckpointError(InsertionctlError):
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
    for key in REQUIRED:
        if key not in data:
            raise CheckpointError(f"{path}: checkpoint lacks {key!r}")
    _check_contents(path, data)
    return data


REQUIRED = ("model", "model_config", "normalization", "recipe", "step", "datasets")


def _check_contents(path: Path, data: dict) -> None:
    """The shape of what a policy or a resumed training reads, so a damaged or hand-made file
    is one CheckpointError here instead of a TypeError or KeyError deep in torch later.
    Whether the weights fit the network is checked where the network is built."""
    from insertionctl.learn.model import ModelConfig

    model = data["model"]
    if not isinstance(model, Mapping) or not model or not all(isinstance(v, torch.Tensor) for v in model.values()):
        raise CheckpointError(f"{path}: checkpoint's 'model' holds no network weights")
    cfg = data["model_config"]
    if not isinstance(cfg, Mapping):
        raise CheckpointError(f"{path}: checkpoint's 'model_config' is not a mapping")
    unknown = sorted(set(cfg) - {f.name for f in dataclasses.fields(ModelConfig)})
    if unknown:
        raise CheckpointError(f"{path}: checkpoint's 'model_config' has unknown field {unknown[0]!r}")
    try:
        ModelConfig(**cfg)
    except (TypeError, ValueError) as exc:  # its own checks (__post_init__) of the values
        raise CheckpointError(f"{path}: checkpoint's 'model_config' is not valid ({' '.join(str(exc).split())})") from None
    norm = data["normalization"]
    if not isinstance(norm, Mapping) or not all(_six_numbers(norm.get(k)) for k in ("mean", "std")):
        raise CheckpointError(f"{path}: checkpoint's 'normalization' needs 'mean' and 'std', 6 numbers each")
    datasets = data["datasets"]
    if not isinstance(datasets, list) or not all(isinstance(d, Mapping) and "task" in d for d in datasets):
        raise CheckpointError(f"{path}: checkpoint's 'datasets' is not a list of datasets with their task")
    camera = data.get("camera", {})
    if not isinstance(camera, Mapping):
        raise CheckpointError(f"{path}: checkpoint's 'camera' is not a mapping")


def _six_numbers(v) -> bool:
    try:
        return len([float(x) for x in v]) == 6
    except (TypeError, ValueError):
        return False


def check_weights(path: Path, expected: dict, given: dict) -> None:
    """Refuse weights of another network in one line (torch lists every key, one per line)."""
    missing = [k for k in expected if k not in given]
    unexpected = [k for k in given if k not in expected]
    shaped = [k for k in expected if k in given and tuple(given[k].shape) != tuple(expected[k].shape)]
    if missing or unexpected or shaped:
        first = (f"missing {missing[0]!r}" if missing else f"unexpected {unexpected[0]!r}" if unexpected else
                 f"{shaped[0]!r} is {tuple(given[shaped[0]].shape)}, not {tuple(expected[shaped[0]].shape)}")
        raise CheckpointError(f"{path}: checkpoint's 'model' weights do not fit the network ({len(missing)} missing, "
                              f"{len(unexpected)} unexpected, {len(shaped)} of another shape; first: {first})")
