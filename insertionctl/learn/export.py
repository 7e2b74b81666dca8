"""The deployable policy: what a cell needs to run a trained network, apart from how it was trained.

`policy.safetensors` holds the inference weights only (no momentum key encoder, no optimiser
moments) and the goal observations; `policy.json` the model config, label normalisation, camera
rig, the tasks and spec fingerprints it was trained on, and the training step. safetensors
rather than a torch pickle: a plain tensor container any runtime can read without running code.
The training checkpoint beside it stays the resumable state.
"""

from __future__ import annotations

import json
from pathlib import Path

import torch

from insertionctl.files import artifact_file, dumps_json, write_atomic
from insertionctl.learn.checkpoint import CheckpointError, _check_contents
from insertionctl.layout import POLICY

FORMAT = "insertionctl-policy"
VERSION = 1
WEIGHTS, MANIFEST = "policy.safetensors", POLICY
TRAINING_ONLY = ("key_backbone.", "key_projection.")  # the momentum encoder: contrastive training only


def inference_weights(state: dict) -> dict[str, torch.Tensor]:
    return {k: v for k, v in state.items() if not k.startswith(TRAINING_ONLY)}


def export_policy(checkpoint: dict, folder: Path) -> Path:
    """Write `policy.safetensors` then `policy.json` (atomically each; the manifest last, so a
    manifest always names weights that are there). Returns the manifest's path."""
    from safetensors.torch import save

    folder = Path(folder)
    tensors = {f"model/{k}": v.detach().cpu().contiguous() for k, v in inference_weights(checkpoint["model"]).items()}
    goals = checkpoint.get("goals") or {}
    for task, goal in goals.items():
        tensors[f"goal/{task}/images"] = torch.as_tensor(goal["images"]).cpu().contiguous()
        tensors[f"goal/{task}/wrench"] = torch.as_tensor(goal["wrench"]).cpu().contiguous()
    write_atomic(folder / WEIGHTS, save(tensors))
    manifest = {
        "format": FORMAT, "version": VERSION, "weights": WEIGHTS, "step": checkpoint["step"],
        "model_config": checkpoint["model_config"], "normalization": checkpoint["normalization"],
        "camera": checkpoint.get("camera", {}), "goals": sorted(goals),
        **({"output_offset": checkpoint["output_offset"]} if "output_offset" in checkpoint else {}),
        "datasets": [{k: d.get(k) for k in ("task", "spec_hash", "fingerprint")} for d in checkpoint["datasets"]],
        "recipe": checkpoint["recipe"].get("name") if isinstance(checkpoint.get("recipe"), dict) else None,
    }
    write_atomic(folder / MANIFEST, (dumps_json(manifest, indent=2) + "\n").encode("utf-8"))
    return folder / MANIFEST


def is_policy(path: Path) -> bool:
    """A policy manifest, or a folder holding one."""
    path = Path(path)
    return path.suffix == ".json" or (path.is_dir() and (path / MANIFEST).is_file())


def load_policy(path: Path) -> dict:
    """The manifest with its tensors, in the shape a checkpoint has (`model`, `model_config`,
    `normalization`, `camera`, `datasets`, `goals`). CheckpointError, one line, if it is not one."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    path = artifact_file(path, MANIFEST)
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except OSError:
        raise CheckpointError(f"{path}: no such policy file") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise CheckpointError(f"{path}: not a policy manifest ({type(exc).__name__})") from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise CheckpointError(f"{path}: not an insertionctl policy (no format={FORMAT!r})")
    if manifest.get("version") != VERSION:
        raise CheckpointError(f"{path}: policy version {manifest.get('version')} is not {VERSION}")
    weights = path.parent / str(manifest.get("weights", WEIGHTS))
    try:
        tensors = load_file(str(weights))
    except (OSError, SafetensorError) as exc:
        raise CheckpointError(f"{weights}: not readable policy weights ({' '.join(str(exc).split())[:160]})") from None
    data = {**manifest, "model": {k[len("model/"):]: v for k, v in tensors.items() if k.startswith("model/")},
            "goals": {t: {"images": tensors.get(f"goal/{t}/images"), "wrench": tensors.get(f"goal/{t}/wrench")}
                      for t in manifest.get("goals", [])}}
    for key in ("model_config", "normalization", "datasets"):
        if key not in data:
            raise CheckpointError(f"{path}: policy lacks {key!r}")
    _check_contents(path, data)
    return data
