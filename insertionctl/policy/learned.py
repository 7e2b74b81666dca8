"""The learned residual policies: Delta (one observation) and Relation (observation vs goal)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from insertionctl.learn.augment import network_input
from insertionctl.files import artifact_file
from insertionctl.learn.checkpoint import CheckpointError, check_weights, load_checkpoint
from insertionctl.learn.threads import use_threads
from insertionctl.learn.export import MANIFEST, inference_weights, is_policy, load_policy
from insertionctl.learn.data import Normalization, stack_images
from insertionctl.learn.model import InsertionNet, ModelConfig
from insertionctl.robot.interface import Observation


class LearnedModel:
    """A trained network on CPU (or `device`), ready for batch-1 inference. `checkpoint` is the
    deployable policy (`policy.json`), a training checkpoint (`checkpoint.pt`), or a training
    folder holding them (the policy when there is one)."""

    def __init__(self, checkpoint: Path, device: str = "cpu", threads: int = 1):
        # one thread: batch-1 inference gains little from more, and an OpenMP pool spinning
        # beside the simulator, or beside a second evaluation, slows the trials down badly
        # (docs/decisions/0017-batch-1-cpu-inference.md)
        if device == "cpu" and threads:
            use_threads(threads)
        if is_policy(checkpoint):
            ck = load_policy(checkpoint)
            self.path = path = artifact_file(checkpoint, MANIFEST)
        else:
            ck = load_checkpoint(checkpoint, map_location=device)
            self.path = path = artifact_file(checkpoint, "checkpoint.pt")
        self.checkpoint = ck
        self.device = torch.device(device)
        self.cfg = ModelConfig(**ck["model_config"])  # its fields are checked when loaded
        self.model = InsertionNet(self.cfg).to(self.device)
        # a policy carries the inference weights only: the momentum encoder stays as built, unused
        expected = self.model.state_dict()
        if path.name == MANIFEST:
            expected = inference_weights(expected)
        check_weights(path, expected, ck["model"])
        self.model.load_state_dict({k: v.to(self.device) for k, v in ck["model"].items()}, strict=path.name != MANIFEST)
        self.model.eval()
        self.norm = Normalization.from_dict(ck["normalization"])
        # train.calibrate's offsets (normalised units); a network trained without them adds nothing
        offset = ck.get("output_offset") or {}
        try:
            self.offset = {head: np.asarray(offset.get(head, np.zeros(6)), dtype=np.float32) for head in ("delta", "relation")}
        except (AttributeError, TypeError, ValueError):
            self.offset = {}
        if len(self.offset) != 2 or any(v.shape != (6,) or not np.isfinite(v).all() for v in self.offset.values()):
            raise CheckpointError(f"{self.path}: 'output_offset' must hold six finite numbers per head")
        self.camera = ck.get("camera", {})
        self.tasks = [d["task"] for d in ck["datasets"]]
        self.camera_config()  # a camera this version cannot render is refused now, not mid-run

    def camera_config(self):
        """The camera the network was trained with (the default one if the checkpoint does not say)."""
        import dataclasses

        from insertionctl.robot.camera_rig import CameraConfig, camera_from_dict

        if not self.camera:
            return CameraConfig()
        unknown = sorted(set(self.camera) - {f.name for f in dataclasses.fields(CameraConfig)})
        if unknown:
            raise CheckpointError(f"{self.path}: checkpoint's 'camera' has unknown field {unknown[0]!r}")
        try:
            return camera_from_dict(self.camera)
        except (TypeError, ValueError) as exc:  # CameraConfig's own checks of the values
            raise CheckpointError(f"{self.path}: checkpoint's 'camera' is not valid ({' '.join(str(exc).split())})") from None

    def _inputs(self, obs: Observation) -> tuple[torch.Tensor, torch.Tensor]:
        images = stack_images(obs.left[None], obs.right[None]).to(self.device)
        wrench = torch.tensor(np.r_[obs.wrench.force, obs.wrench.moment][None], dtype=torch.float32, device=self.device)
        return network_input(images, self.cfg.image_size, self.cfg.zoom), wrench

    @torch.inference_mode()
    def features(self, obs: Observation) -> torch.Tensor:
        return self.model.features(*self._inputs(obs))

    @torch.inference_mode()
    def delta(self, obs: Observation) -> np.ndarray:
        """The correction Delta (m, rad) predicted from one observation."""
        out = self.model.delta_head(self.features(obs))[0].cpu().numpy()
        return self.norm.denormalise(out + self.offset["delta"])

    @torch.inference_mode()
    def relation(self, obs: Observation, goal_features: torch.Tensor) -> np.ndarray:
        """Delta_obs - Delta_goal (m, rad): with the goal at L_final, the correction itself."""
        f = self.features(obs)
        out = self.model.relation_from_features(f, goal_features)[0].cpu().numpy()
        return (out + self.offset["relation"]) * self.norm.std


def delta_corrector(model: LearnedModel):
    return model.delta


def relation_corrector(model: LearnedModel, goal: Observation):
    goal_features = model.features(goal)
    return lambda obs: model.relation(obs, goal_features)
