"""Batch-shared image augmentations for stacked stereo images (paper, "Data Augmentation").

Images are float tensors (B, 6, H, W) in [0, 1]: left RGB then right RGB. The paper gives every
sample of a batch the same augmentation, and a relation pair (i, k) must be augmented
consistently, so parameters are drawn once (`sample_params`) and then applied (`apply`) to
every sample, and to both members of a pair (`augment_pair`).

Order of `apply`: colour jitter, one affine warp (crop + resize + rotation + translation),
erase, random convolution. The paper lists "resize, random crop, color jitter, translation,
rotation, erase, random convolution"; jittering before the warp only moves the contrast
mean's support from the crop to the whole image, and keeps the warp's padding exactly 0.

The warp pads with zeros (black), not the border: replicating edge pixels would smear
plug or socket edges into the corners and invent structure that a rotation never shows.
Strength values are not given in the paper; the presets are reasoned guesses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F

RGB = 3
_LUMA = (0.299, 0.587, 0.114)  # ITU-R 601 grey, as torchvision's rgb_to_grayscale
_ERASE_RATIO = (0.3, 3.3)  # aspect range of the erased box, as torchvision's RandomErasing
_ERASE_MIN_AREA = 0.02  # fraction of the image; smaller boxes hide nothing useful
_CROP_TRIES = 10


@dataclass(frozen=True)
class AugmentConfig:
    size: int = 64  # output width = height (px)
    enabled: bool = True  # False: only resize to `size`
    crop_scale: tuple[float, float] = (1.0, 1.0)  # crop area, fraction of the input area
    crop_ratio: tuple[float, float] = (1.0, 1.0)  # crop aspect w/h relative to the input's aspect
    translate: float = 0.0  # max shift on each axis, fraction of the output size
    rotate_deg: float = 0.0  # max rotation either way (deg), about the image centre
    brightness: float = 0.0  # gain drawn from [1 - b, 1 + b]
    contrast: float = 0.0  # blend with the image's grey mean, factor from [1 - c, 1 + c]
    saturation: float = 0.0  # blend with the pixel's grey, factor from [1 - s, 1 + s]
    channel_gain: float = 0.0  # hue-free colour shift: per R, G, B gain from [1 - g, 1 + g]
    erase_prob: float = 0.0  # chance that one box of the output is filled with a grey level
    erase_max_area: float = 0.0  # largest erased box, fraction of the output area
    random_conv_prob: float = 0.0  # chance of a random 3x3 RGB->RGB convolution (Lee et al. 2020)

    def __post_init__(self) -> None:
        if self.size < 1:
            raise ValueError(f"size must be positive, got {self.size}")
        lo, hi = self.crop_scale
        if not 0.0 < lo <= hi <= 1.0:
            raise ValueError(f"crop_scale must satisfy 0 < lo <= hi <= 1, got {self.crop_scale}")
        lo, hi = self.crop_ratio
        if not 0.0 < lo <= hi:
            raise ValueError(f"crop_ratio must satisfy 0 < lo <= hi, got {self.crop_ratio}")
        for name in ("translate", "rotate_deg", "erase_max_area"):
            if getattr(self, name) < 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        for name in ("brightness", "contrast", "saturation", "channel_gain"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be in [0, 1], got {getattr(self, name)}")
        for name in ("erase_prob", "random_conv_prob"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} must be a probability, got {getattr(self, name)}")
        if self.erase_prob > 0.0 and not _ERASE_MIN_AREA <= self.erase_max_area <= 1.0:
            raise ValueError(f"erase_max_area must be in [{_ERASE_MIN_AREA}, 1] when erasing, "
                             f"got {self.erase_max_area}")


def regression_preset(size: int, erase_prob: float = 0.5, random_conv_prob: float = 0.25) -> AugmentConfig:
    """Delta / Relation losses: resize, mild crop, colour jitter, small shift, erase, random conv.

    No rotation by default: an image rotation is not a turn of the tool (the cameras look at
    45 degrees), so it changes the apparent yaw of the hole while the yaw label stays, and the
    network then does not learn yaw. The crop is kept mild for the same reason: zooming by s
    scales every apparent offset by s.

    Erase and random convolution are the paper's; the default recipe turns both off
    (`train.augment.erase`, `random_conv`): usb's yaw shows only as a sub-pixel skew of the
    receptacle's edges, and they hide it, so the network does not fit yaw even on its training
    rows (docs/decisions/0008-no-contrastive-term-by-default.md).
    """
    return AugmentConfig(
        size=size, crop_scale=(0.9, 1.0), crop_ratio=(0.95, 1.05), translate=0.03, rotate_deg=0.0,
        brightness=0.3, contrast=0.3, saturation=0.3, channel_gain=0.1,
        erase_prob=erase_prob, erase_max_area=0.1, random_conv_prob=random_conv_prob,
    )


def contrastive_preset(size: int, erase_prob: float = 0.5, rotate_deg: float = 30.0) -> AugmentConfig:
    """Contrastive loss: RandomResizedCrop, strong shift, strong rotation, erase; no colour change."""
    return AugmentConfig(
        size=size, crop_scale=(0.4, 1.0), crop_ratio=(3 / 4, 4 / 3), translate=0.2, rotate_deg=rotate_deg,
        erase_prob=erase_prob, erase_max_area=0.2,
    )


@dataclass(frozen=True, eq=False)  # a tensor field makes field-wise == ambiguous
class AugmentParams:
    """One draw of augmentation parameters; shared by every image it is applied to."""

    size: int  # output width = height (px)
    crop: tuple[float, float, float, float] = (0.5, 0.5, 1.0, 1.0)  # centre x, centre y, width, height; input fractions
    angle_deg: float = 0.0  # counter-clockwise as seen in the image
    translate: tuple[float, float] = (0.0, 0.0)  # shift right, down; fractions of the output size
    brightness: float = 1.0
    contrast: float = 1.0
    saturation: float = 1.0
    gains: tuple[float, float, float] = (1.0, 1.0, 1.0)
    erase: tuple[int, int, int, int, float] | None = None  # top, left, height, width (px), grey level
    kernel: torch.Tensor | None = None  # (3, 3, 3, 3) RGB->RGB convolution weights

    @property
    def is_identity_warp(self) -> bool:
        return self.crop == (0.5, 0.5, 1.0, 1.0) and self.angle_deg == 0.0 and self.translate == (0.0, 0.0)


def _uniform(g: torch.Generator, lo: float, hi: float) -> float:
    return lo + (hi - lo) * float(torch.rand((), generator=g, dtype=torch.float64))


def _sample_crop(cfg: AugmentConfig, g: torch.Generator) -> tuple[float, float, float, float]:
    log_lo, log_hi = math.log(cfg.crop_ratio[0]), math.log(cfg.crop_ratio[1])
    for _ in range(_CROP_TRIES):
        area = _uniform(g, *cfg.crop_scale)
        ratio = math.exp(_uniform(g, log_lo, log_hi))
        w, h = math.sqrt(area * ratio), math.sqrt(area / ratio)
        if w <= 1.0 and h <= 1.0:
            break
    else:  # the ratio range cannot fit this area: keep the area's scale, squash into the image
        w, h = min(w, 1.0), min(h, 1.0)
    return _uniform(g, w / 2, 1 - w / 2), _uniform(g, h / 2, 1 - h / 2), w, h


def _sample_erase(cfg: AugmentConfig, g: torch.Generator) -> tuple[int, int, int, int, float]:
    area = _uniform(g, _ERASE_MIN_AREA, cfg.erase_max_area) * cfg.size**2
    ratio = math.exp(_uniform(g, math.log(_ERASE_RATIO[0]), math.log(_ERASE_RATIO[1])))
    h = min(cfg.size, max(1, round(math.sqrt(area / ratio))))
    w = min(cfg.size, max(1, round(math.sqrt(area * ratio))))
    top = int(torch.randint(0, cfg.size - h + 1, (), generator=g))
    left = int(torch.randint(0, cfg.size - w + 1, (), generator=g))
    return top, left, h, w, _uniform(g, 0.0, 1.0)


def _sample_kernel(g: torch.Generator) -> torch.Tensor:
    # Xavier-normal, as the random network of Lee et al.: fan_in = fan_out = 3 * 3 * 3.
    std = math.sqrt(2.0 / (2 * RGB * 9))
    return torch.randn(RGB, RGB, 3, 3, generator=g) * std


def sample_params(cfg: AugmentConfig, generator: torch.Generator) -> AugmentParams:
    """Draw one set of parameters; a disabled config gives the identity (resize only)."""
    if not cfg.enabled:
        return AugmentParams(size=cfg.size)
    g = generator

    def factor(strength: float) -> float:
        return _uniform(g, 1.0 - strength, 1.0 + strength) if strength > 0.0 else 1.0

    crop = _sample_crop(cfg, g) if cfg.crop_scale != (1.0, 1.0) else (0.5, 0.5, 1.0, 1.0)
    angle = _uniform(g, -cfg.rotate_deg, cfg.rotate_deg) if cfg.rotate_deg > 0.0 else 0.0
    t = cfg.translate
    shift = (_uniform(g, -t, t), _uniform(g, -t, t)) if t > 0.0 else (0.0, 0.0)
    brightness, contrast, saturation = factor(cfg.brightness), factor(cfg.contrast), factor(cfg.saturation)
    gains = (factor(cfg.channel_gain), factor(cfg.channel_gain), factor(cfg.channel_gain))
    erase = _sample_erase(cfg, g) if _uniform(g, 0.0, 1.0) < cfg.erase_prob else None
    kernel = _sample_kernel(g) if _uniform(g, 0.0, 1.0) < cfg.random_conv_prob else None
    return AugmentParams(cfg.size, crop, angle, shift, brightness, contrast, saturation, gains, erase, kernel)


def _as_rgb_pairs(images: torch.Tensor) -> torch.Tensor:
    """(B, 3k, H, W) -> (B, k, 3, H, W): one RGB image per camera, so each gets the same colour op."""
    b, c, h, w = images.shape
    if c % RGB != 0:
        raise ValueError(f"expected a multiple of 3 channels (stacked RGB images), got {c}")
    return images.reshape(b, c // RGB, RGB, h, w)


def _colour(p: AugmentParams, images: torch.Tensor) -> torch.Tensor:
    if (p.brightness, p.contrast, p.saturation, p.gains) == (1.0, 1.0, 1.0, (1.0, 1.0, 1.0)):
        return images
    x = _as_rgb_pairs(images)
    luma = x.new_tensor(_LUMA).view(RGB, 1, 1)
    if p.brightness != 1.0:
        x = (x * p.brightness).clamp(0.0, 1.0)
    if p.contrast != 1.0:
        mean = (x * luma).sum(dim=2, keepdim=True).mean(dim=(-2, -1), keepdim=True)
        x = (p.contrast * x + (1.0 - p.contrast) * mean).clamp(0.0, 1.0)
    if p.saturation != 1.0:
        grey = (x * luma).sum(dim=2, keepdim=True)
        x = (p.saturation * x + (1.0 - p.saturation) * grey).clamp(0.0, 1.0)
    if p.gains != (1.0, 1.0, 1.0):
        x = (x * x.new_tensor(p.gains).view(RGB, 1, 1)).clamp(0.0, 1.0)
    return x.reshape(images.shape)


def warp_matrix(p: AugmentParams) -> torch.Tensor:
    """(2, 3) affine_grid theta: output normalised coords -> input normalised coords.

    Forward, the crop is stretched to the output, turned by `angle_deg` about the centre and
    shifted; sampling needs the inverse: undo the shift, undo the turn, map into the crop.
    """
    cx, cy, w, h = p.crop
    a = math.radians(p.angle_deg)
    c, s = math.cos(a), math.sin(a)
    # Image y points down, so a counter-clockwise turn on screen is [[c, s], [-s, c]]; inverse below.
    rot_inv = torch.tensor([[c, -s], [s, c]], dtype=torch.float64)
    scale = torch.diag(torch.tensor([w, h], dtype=torch.float64))
    shift = 2.0 * torch.tensor(p.translate, dtype=torch.float64)  # fractions -> normalised units
    centre = torch.tensor([2.0 * cx - 1.0, 2.0 * cy - 1.0], dtype=torch.float64)
    m = scale @ rot_inv
    return torch.cat([m, (centre - m @ shift).unsqueeze(1)], dim=1)


def resize(images: torch.Tensor, size: int) -> torch.Tensor:
    """Bilinear resize to size x size, antialiased when shrinking; untouched if already that size."""
    if images.shape[-2:] == (size, size):
        return images
    out = F.interpolate(images, size=(size, size), mode="bilinear", align_corners=False, antialias=True)
    return out.clamp(0.0, 1.0)  # filter weights sum to 1 only up to rounding: 1 + 1e-7 happens


def views(images: torch.Tensor, size: int, zoom: float = 1.0) -> torch.Tensor:
    """What the trunk is given from the cameras' images (B, 6, H, W): with zoom 1 the images
    themselves (augment or `network_input` brings them to `size`); with zoom > 1 each is
    shrunk to size x size and followed by its central 1/zoom, also at size x size, so
    (B, 12, size, size). The central part is where the hole and the pin tips meet when they
    are close, and it keeps the camera's own pixels there (native H >= zoom * size)."""
    if zoom <= 1.0:
        return images
    h, w = images.shape[-2:]
    ch, cw = max(1, round(h / zoom)), max(1, round(w / zoom))
    top, left = (h - ch) // 2, (w - cw) // 2
    centre = images[..., top:top + ch, left:left + cw]
    return torch.cat([resize(images, size), resize(centre, size)], dim=1)


def network_input(images: torch.Tensor, size: int, zoom: float = 1.0) -> torch.Tensor:
    """Un-augmented camera images (B, 6, H, W) as the network takes them."""
    return resize(views(images, size, zoom), size)


def _warp(p: AugmentParams, images: torch.Tensor) -> torch.Tensor:
    if p.is_identity_warp:
        return resize(images, p.size)
    h_in, w_in = images.shape[-2:]
    # grid_sample does not filter: shrink first so the crop holds about size x size pixels.
    sx, sy = p.size / (p.crop[2] * w_in), p.size / (p.crop[3] * h_in)
    if sx < 1.0 or sy < 1.0:
        images = F.interpolate(images, size=(max(1, round(h_in * min(sy, 1.0))), max(1, round(w_in * min(sx, 1.0)))),
                               mode="bilinear", align_corners=False, antialias=True)
    b, c = images.shape[:2]
    theta = warp_matrix(p).to(images).expand(b, 2, 3)
    grid = F.affine_grid(theta, [b, c, p.size, p.size], align_corners=False)
    out = F.grid_sample(images, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    return out.clamp(0.0, 1.0)


def _erase(p: AugmentParams, images: torch.Tensor) -> torch.Tensor:
    if p.erase is None:
        return images
    top, left, h, w, value = p.erase
    out = images.clone()
    out[..., top:top + h, left:left + w] = value  # same box in both cameras' images
    return out


def _random_conv(p: AugmentParams, images: torch.Tensor) -> torch.Tensor:
    if p.kernel is None:
        return images
    k = images.shape[1] // RGB
    # groups=k: each camera's RGB is convolved on its own, all with the one kernel.
    weight = p.kernel.to(images).repeat(k, 1, 1, 1)
    padded = F.pad(images, (1, 1, 1, 1), mode="replicate")  # no dark frame from zero padding
    return F.conv2d(padded, weight, groups=k).clamp(0.0, 1.0)


def apply(params: AugmentParams, images: torch.Tensor) -> torch.Tensor:
    """Apply one parameter set to every sample of `images` (B, 3k, H, W) -> (B, 3k, size, size)."""
    if images.ndim != 4:
        raise ValueError(f"expected (B, C, H, W) images, got shape {tuple(images.shape)}")
    x = _colour(params, images)
    x = _warp(params, x)
    x = _erase(params, x)
    return _random_conv(params, x)


def augment(cfg: AugmentConfig, images: torch.Tensor, generator: torch.Generator) -> torch.Tensor:
    """Draw one parameter set and apply it to the whole batch."""
    return apply(sample_params(cfg, generator), images)


def augment_pair(cfg: AugmentConfig, a: torch.Tensor, b: torch.Tensor,
                 generator: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """The same draw applied to both tensors, e.g. the two observations of a relation pair."""
    params = sample_params(cfg, generator)
    return apply(params, a), apply(params, b)
