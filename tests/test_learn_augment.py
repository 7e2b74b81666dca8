"""Batch-shared augmentations: identity when off, really shared, geometry where the math says."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest
import torch
import torch.nn.functional as F

from insertionctl.learn.augment import (
    AugmentConfig,
    AugmentParams,
    apply,
    augment,
    augment_pair,
    contrastive_preset,
    network_input,
    regression_preset,
    resize,
    sample_params,
    views,
)


pytestmark = pytest.mark.usefixtures("torch_one_thread")


def _gen(seed: int) -> torch.Generator:
    return torch.Generator().manual_seed(seed)


def _images(b: int = 3, size: int = 32, seed: int = 0) -> torch.Tensor:
    # Smooth random images: bilinear upsampling of coarse noise, like real scenes more than iid noise.
    g = _gen(seed)
    coarse = torch.rand(b, 6, 6, 6, generator=g)
    return F.interpolate(coarse, size=(size, size), mode="bilinear", align_corners=False).clamp(0, 1)


def _marker(size: int, row: int, col: int, b: int = 1) -> torch.Tensor:
    x = torch.zeros(b, 6, size, size)
    x[..., row, col] = 1.0
    return x


def _centroid(img: torch.Tensor) -> tuple[float, float]:
    """(row, col) intensity centroid of a (C, H, W) image."""
    w = img.sum(0)
    rows, cols = torch.meshgrid(torch.arange(w.shape[0], dtype=w.dtype), torch.arange(w.shape[1], dtype=w.dtype),
                                indexing="ij")
    return float((w * rows).sum() / w.sum()), float((w * cols).sum() / w.sum())


def _everything(size: int) -> AugmentConfig:
    """Regression preset with erase and random convolution always on."""
    return replace(regression_preset(size), erase_prob=1.0, random_conv_prob=1.0)


def test_disabled_is_identity_at_same_size_and_plain_resize_otherwise():
    cfg = AugmentConfig(size=32, enabled=False)
    x = _images(size=32)
    assert torch.equal(augment(cfg, x, _gen(0)), x)
    big = _images(size=48)
    expected = F.interpolate(big, size=(32, 32), mode="bilinear", align_corners=False, antialias=True).clamp(0, 1)
    assert torch.equal(augment(cfg, big, _gen(0)), expected)


def test_copies_of_one_image_stay_identical():
    x = _images(b=1).expand(4, -1, -1, -1).contiguous()
    for cfg in (_everything(32), contrastive_preset(32)):
        out = augment(cfg, x, _gen(3))
        assert not torch.allclose(out[0], x[0])  # it did augment
        for i in range(1, 4):
            assert torch.equal(out[i], out[0])


def test_colour_and_random_conv_identical_on_left_and_right_images():
    x = _images(b=2)
    x[:, 3:] = x[:, :3]
    params = sample_params(_everything(32), _gen(5))
    assert params.kernel is not None and params.erase is not None
    out = apply(params, x)
    assert torch.equal(out[:, 3:], out[:, :3])


def test_pair_gets_the_same_augmentation():
    x = _images()
    a, b = augment_pair(_everything(32), x, x.clone(), _gen(7))
    assert torch.equal(a, b)

    # Different content, same marker pixel: the marker must land in the same place in both.
    cfg = replace(contrastive_preset(32), erase_prob=0.0)
    marked = _marker(32, 10, 21)
    other = 0.1 * torch.rand(1, 6, 32, 32, generator=_gen(1))
    other[..., 10, 21] = 1.0
    for seed in range(5):
        a, b = augment_pair(cfg, marked, other, _gen(seed))
        pa = divmod(int(a[0].sum(0).argmax()), 32)
        pb = divmod(int(b[0].sum(0).argmax()), 32)
        assert abs(pa[0] - pb[0]) <= 1 and abs(pa[1] - pb[1]) <= 1, (seed, pa, pb)


def test_different_seeds_give_different_outputs():
    x = _images()
    for cfg in (regression_preset(32), contrastive_preset(32)):
        a, b = augment(cfg, x, _gen(0)), augment(cfg, x, _gen(1))
        assert (a - b).abs().max() > 1e-2
        assert torch.equal(a, augment(cfg, x, _gen(0)))  # and the same seed repeats


def test_quarter_turn_is_counter_clockwise_and_exact():
    # 33 px: the centre is pixel (16, 16), so a quarter turn maps pixels onto pixels.
    out = apply(AugmentParams(size=33, angle_deg=90.0), _marker(33, 16, 26))
    assert divmod(int(out[0, 0].argmax()), 33) == (6, 16)  # right of centre -> above it
    assert float(out[0, 0, 6, 16]) == pytest.approx(1.0, abs=1e-5)


def test_sampled_rotation_moves_marker_where_the_affine_math_says():
    cfg = AugmentConfig(size=33, rotate_deg=40.0)
    centre, radius = 16.0, 10.0
    for seed in range(4):
        params = sample_params(cfg, _gen(seed))
        assert 0.0 < abs(params.angle_deg) <= 40.0
        out = apply(params, _marker(33, 16, 26))
        a = math.radians(params.angle_deg)
        # Image rows grow downwards: counter-clockwise on screen takes (dx, 0) to (dx cos a, -dx sin a).
        expected = (centre - radius * math.sin(a), centre + radius * math.cos(a))
        got = _centroid(out[0])
        assert math.dist(got, expected) <= 1.0, (params.angle_deg, got, expected)


def test_translation_and_crop_are_where_expected():
    out = apply(AugmentParams(size=32, translate=(0.25, -0.125)), _marker(32, 12, 5))
    assert divmod(int(out[0, 0].argmax()), 32) == (8, 13)  # 8 px right, 4 px up
    x = _images(size=64)
    quarter = apply(AugmentParams(size=32, crop=(0.25, 0.25, 0.5, 0.5)), x)
    torch.testing.assert_close(quarter, x[..., :32, :32], atol=1e-5, rtol=0)


@pytest.mark.parametrize("make", [_everything, contrastive_preset, regression_preset])
def test_outputs_in_unit_range_with_requested_size(make):
    x = _images(b=2, size=48)
    for seed in range(3):
        out = augment(make(32), x, _gen(seed))
        assert out.shape == (2, 6, 32, 32)
        assert float(out.min()) >= 0.0 and float(out.max()) <= 1.0


def test_config_rejects_nonsense():
    with pytest.raises(ValueError):
        AugmentConfig(crop_scale=(0.0, 1.0))
    with pytest.raises(ValueError):
        AugmentConfig(erase_prob=1.5)
    with pytest.raises(ValueError):
        AugmentConfig(brightness=2.0)


# ------------------------------------------------------------------ zoomed views
def test_zoom_one_gives_the_images_as_they_are():
    x = torch.rand(2, 6, 40, 40, generator=_gen(3))
    assert views(x, 20, 1.0) is x
    assert network_input(x, 20, 1.0).shape == (2, 6, 20, 20)


def test_zoom_adds_the_central_part_at_the_cameras_own_pixels():
    x = torch.rand(2, 6, 64, 64, generator=_gen(4))
    v = views(x, 32, 2.0)
    assert v.shape == (2, 12, 32, 32)
    # the full view, shrunk; then the central 32 x 32 of each camera, untouched
    assert torch.equal(v[:, :6], resize(x, 32))
    assert torch.equal(v[:, 6:], x[..., 16:48, 16:48])
    # a mark off the centre shows in the full view only; one at the centre in both
    y = torch.zeros(1, 6, 64, 64)
    y[..., 2:6, 2:6] = 1.0
    assert views(y, 32, 2.0)[:, 6:].max() == 0 and views(y, 32, 2.0)[:, :6].max() > 0
    y = torch.zeros(1, 6, 64, 64)
    y[..., 30:34, 30:34] = 1.0
    z = views(y, 32, 2.0)
    assert z[:, 6:].sum() > 3 * z[:, :6].sum() > 0  # four times the pixels on it when zoomed


def test_zoomed_views_augment_as_one_stack():
    x = torch.rand(2, 6, 64, 64, generator=_gen(5))
    p = sample_params(regression_preset(32), _gen(6))
    out = apply(p, views(x, 32, 2.0))
    assert out.shape == (2, 12, 32, 32) and 0.0 <= float(out.min()) and float(out.max()) <= 1.0
