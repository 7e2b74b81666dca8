"""The multi-objective network of InsertionNet 2.0 ("Multi-Objective Regression Residual Policy").

One ResNet18 trunk phi serves three heads that are trained together
(loss = l_contrastive + l_Delta + l_Relation):

- delta: observation O = (Img, F, M) -> the 6-D correction Delta (in whatever normalised
  units the trainer scales its labels to);
- relation: two observations i, k -> Delta_i - Delta_k; with k an image of the goal state
  (Delta_k = 0) this is the correction from i, which is what makes one-shot use possible;
- contrastive: CURL-style InfoNCE between a query from phi and a key from a momentum copy phi'.

Images are (B, 6, H, W) in [0, 1], left RGB then right RGB; the wrench is (B, 6), force (N)
then moment (N m), as the sensor gives it: the network only ever sees its direction.
"""

from __future__ import annotations

import copy
from collections.abc import Iterator
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn

from insertionctl.learn.resnet import FEATURE_DIM, resnet18_features

IMAGE_CHANNELS = 6
MAX_ZOOM = 8.0
FT_FEATURES = 8  # force direction (3), moment direction (3), two contact flags
DELTA_DIM = 6  # dx, dy, dz, dtheta_x, dtheta_y, dtheta_z
# ImageNet statistics, so torchvision weights see inputs scaled as in their training.
_MEAN = (0.485, 0.456, 0.406)
_STD = (0.229, 0.224, 0.225)


@dataclass(frozen=True)
class ModelConfig:
    image_size: int = 64  # input width = height (px); the trunk itself takes any size
    feature_dim: int = FEATURE_DIM  # phi's pooled output; fixed by ResNet18
    ft_hidden: int = 64  # width of the F/T encoder
    head_hidden: int = 256  # width of the fused feature and of the heads' hidden layer
    projection_dim: int = 128  # contrastive embedding
    momentum: float = 0.999  # m in phi' = m phi' + (1 - m) phi
    temperature: float = 0.1  # InfoNCE softmax temperature on cosine similarity
    force_epsilon: float = 0.5  # |F| below this (N): no contact, direction undefined
    moment_epsilon: float = 0.02  # |M| below this (N m): no contact, direction undefined
    # > 1: a second pair of views, the central 1/zoom of each camera image, stacked after the
    # full ones (learn.views): more pixels on the hole for the same trunk and input size
    zoom: float = 1.0

    @property
    def image_channels(self) -> int:
        return IMAGE_CHANNELS * (2 if self.zoom > 1.0 else 1)

    def __post_init__(self) -> None:
        if self.feature_dim != FEATURE_DIM:
            raise ValueError(f"feature_dim is fixed by ResNet18 at {FEATURE_DIM}, got {self.feature_dim}")
        if not 0.0 <= self.momentum <= 1.0:
            raise ValueError(f"momentum must be in [0, 1], got {self.momentum}")
        if self.temperature <= 0.0:
            raise ValueError(f"temperature must be positive, got {self.temperature}")
        # A positive epsilon is what keeps an exact zero wrench away from 0 / 0.
        if self.force_epsilon <= 0.0 or self.moment_epsilon <= 0.0:
            raise ValueError("force_epsilon and moment_epsilon must be positive")
        if not 1.0 <= self.zoom <= MAX_ZOOM:
            raise ValueError(f"zoom must be in [1, {MAX_ZOOM:g}], got {self.zoom}")


def _direction(v: torch.Tensor, epsilon: float) -> tuple[torch.Tensor, torch.Tensor]:
    norm = torch.linalg.vector_norm(v, dim=-1, keepdim=True)
    contact = norm >= epsilon
    # clamp_min only guards the division; `where` then discards those rows.
    unit = torch.where(contact, v / norm.clamp_min(epsilon), torch.zeros_like(v))
    return unit, contact.to(v.dtype)


def ft_directions(force: torch.Tensor, moment: torch.Tensor, cfg: ModelConfig) -> torch.Tensor:
    """(..., 3) force and moment -> (..., 8): unit F, unit M, F-contact flag, M-contact flag.

    The paper feeds direction, not magnitude. A vector under its epsilon is sensor noise, whose
    direction is meaningless, so it becomes zeros with flag 0.
    """
    f, f_on = _direction(force, cfg.force_epsilon)
    m, m_on = _direction(moment, cfg.moment_epsilon)
    return torch.cat([f, m, f_on, m_on], dim=-1)


def _mlp(d_in: int, d_hidden: int, d_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Linear(d_in, d_hidden), nn.ReLU(inplace=True), nn.Linear(d_hidden, d_out))


class InsertionNet(nn.Module):
    """Shared trunk phi with delta, relation and contrastive heads, plus the momentum key encoder.

    The key encoder (`key_backbone`, `key_projection`) is registered, so it moves with `.to()`
    and is saved in the state_dict, but its parameters have requires_grad=False: give the
    optimiser `trainable_parameters()`.
    """

    def __init__(self, cfg: ModelConfig | None = None):
        super().__init__()
        self.cfg = cfg = cfg or ModelConfig()
        self.backbone = resnet18_features(cfg.image_channels)
        self.ft_encoder = nn.Sequential(_mlp(FT_FEATURES, cfg.ft_hidden, cfg.ft_hidden), nn.ReLU(inplace=True))
        self.fusion = nn.Sequential(nn.Linear(cfg.feature_dim + cfg.ft_hidden, cfg.head_hidden), nn.ReLU(inplace=True))
        self.delta_head = _mlp(cfg.head_hidden, cfg.head_hidden, DELTA_DIM)
        self.relation_head = _mlp(3 * cfg.head_hidden, cfg.head_hidden, DELTA_DIM)
        self.projection = _mlp(cfg.feature_dim, cfg.feature_dim, cfg.projection_dim)
        # Channels-last convolutions: faster and steadier batch-1 CPU inference
        # (docs/decisions/0017-batch-1-cpu-inference.md).
        self.backbone.to(memory_format=torch.channels_last)
        self.key_backbone = copy.deepcopy(self.backbone)
        self.key_projection = copy.deepcopy(self.projection)
        for p in self.key_encoder_parameters():
            p.requires_grad_(False)
        self.register_buffer("pixel_mean", torch.tensor(_MEAN * (cfg.image_channels // 3)).view(1, -1, 1, 1), persistent=False)
        self.register_buffer("pixel_std", torch.tensor(_STD * (cfg.image_channels // 3)).view(1, -1, 1, 1), persistent=False)

    # -- parameter groups --------------------------------------------------------------------
    def key_encoder_parameters(self) -> Iterator[nn.Parameter]:
        """phi' and its projection: updated only by `momentum_update`."""
        yield from self.key_backbone.parameters()
        yield from self.key_projection.parameters()

    def trainable_parameters(self) -> Iterator[nn.Parameter]:
        """Everything the optimiser should update (all but the key encoder)."""
        return (p for p in self.parameters() if p.requires_grad)

    # -- encoders ----------------------------------------------------------------------------
    def _normalise(self, images: torch.Tensor) -> torch.Tensor:
        x = (images - self.pixel_mean) / self.pixel_std
        return x.contiguous(memory_format=torch.channels_last)  # match the trunk's layout

    def encode_ft(self, wrench: torch.Tensor) -> torch.Tensor:
        """(B, 6) force (N) and moment (N m) -> (B, ft_hidden)."""
        return self.ft_encoder(ft_directions(wrench[..., :3], wrench[..., 3:], self.cfg))

    def features(self, images: torch.Tensor, ft: torch.Tensor) -> torch.Tensor:
        """Fused observation feature f = fusion(phi(images), F/T code): (B, head_hidden)."""
        visual = self.backbone(self._normalise(images))
        return self.fusion(torch.cat([visual, self.encode_ft(ft)], dim=-1))

    # -- heads -------------------------------------------------------------------------------
    def delta(self, images: torch.Tensor, ft: torch.Tensor) -> torch.Tensor:
        """Predicted correction Delta for each observation: (B, 6)."""
        return self.delta_head(self.features(images, ft))

    def relation_from_features(self, f_i: torch.Tensor, f_k: torch.Tensor) -> torch.Tensor:
        """Delta_i - Delta_k from fused features; lets a goal image's feature be computed once.

        Either side may have batch 1 (e.g. one goal image against a batch of observations).
        """
        f_i, f_k = torch.broadcast_tensors(f_i, f_k)
        return self.relation_head(torch.cat([f_i, f_k, f_i - f_k], dim=-1))

    def relation(self, images_i: torch.Tensor, ft_i: torch.Tensor,
                 images_k: torch.Tensor, ft_k: torch.Tensor) -> torch.Tensor:
        """Predicted Delta_i - Delta_k for pairs of observations of one task: (B, 6)."""
        if images_i.shape == images_k.shape:
            # One trunk pass over both halves: half the kernel launches, and BatchNorm sees both.
            f = self.features(torch.cat([images_i, images_k]), torch.cat([ft_i, ft_k]))
            f_i, f_k = f.chunk(2)
        else:
            f_i, f_k = self.features(images_i, ft_i), self.features(images_k, ft_k)
        return self.relation_from_features(f_i, f_k)

    # -- contrastive -------------------------------------------------------------------------
    def query(self, images: torch.Tensor) -> torch.Tensor:
        """Unit-norm contrastive embedding through phi: (B, projection_dim)."""
        return F.normalize(self.projection(self.backbone(self._normalise(images))), dim=-1)

    @torch.no_grad()
    def key(self, images: torch.Tensor) -> torch.Tensor:
        """Unit-norm contrastive embedding through phi'; never carries gradient.

        In train mode phi' normalises with the batch's own statistics, as MoCo's key encoder
        does; the running statistics this leaves behind are overwritten by `momentum_update`.
        """
        return F.normalize(self.key_projection(self.key_backbone(self._normalise(images))), dim=-1)

    def contrastive_loss(self, view_a: torch.Tensor, view_b: torch.Tensor) -> torch.Tensor:
        """InfoNCE: sample j's view_a must pick out its own view_b among the batch's.

        Similarity is cosine over temperature (as SimCLR / MoCo) rather than CURL's bilinear
        W: one parameter fewer to learn, and the loss is bounded for any embedding scale.
        """
        q = self.query(view_a)
        k = self.key(view_b)
        logits = q @ k.T / self.cfg.temperature
        return F.cross_entropy(logits, torch.arange(q.shape[0], device=q.device))

    @torch.no_grad()
    def momentum_update(self) -> None:
        """phi' = m phi' + (1 - m) phi for every parameter; BatchNorm buffers are copied."""
        m = self.cfg.momentum
        for source, target in ((self.backbone, self.key_backbone), (self.projection, self.key_projection)):
            for q, k in zip(source.parameters(), target.parameters(), strict=True):
                # Two roundings, as the formula reads: add_(alpha=) may fuse into one FMA.
                k.mul_(m).add_(q * (1.0 - m))
            for q, k in zip(source.buffers(), target.buffers(), strict=True):
                k.copy_(q)

    def forward(self, images: torch.Tensor, ft: torch.Tensor) -> torch.Tensor:
        """The Delta policy."""
        return self.delta(images, ft)
