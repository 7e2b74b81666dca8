"""The multi-objective network: F/T directions, head shapes, gradient paths, momentum encoder, InfoNCE."""

from __future__ import annotations

import math
from collections.abc import Callable

import pytest
import torch
import torch.nn.functional as F

from insertionctl.learn.model import InsertionNet, ModelConfig, ft_directions

B, SIZE = 4, 32


pytestmark = pytest.mark.usefixtures("torch_one_thread")


@pytest.fixture(scope="module")
def batch() -> dict[str, torch.Tensor]:
    g = torch.Generator().manual_seed(0)
    return {
        "img_i": torch.rand(B, 6, SIZE, SIZE, generator=g),
        "img_k": torch.rand(B, 6, SIZE, SIZE, generator=g),
        "ft_i": torch.randn(B, 6, generator=g) * 5.0,
        "ft_k": torch.randn(B, 6, generator=g) * 5.0,
    }


def _model(**kw) -> InsertionNet:
    torch.manual_seed(0)
    return InsertionNet(ModelConfig(image_size=SIZE, **kw))


# -- F/T directions ----------------------------------------------------------------------------

def test_ft_directions_are_scale_invariant_unit_vectors():
    cfg = ModelConfig()
    f = torch.tensor([[3.0, -4.0, 12.0], [1.0, 0.0, 0.0]])
    m = torch.tensor([[0.1, 0.2, -0.2], [0.0, 0.0, -0.5]])
    out = ft_directions(f, m, cfg)
    assert out.shape == (2, 8)
    torch.testing.assert_close(ft_directions(10 * f, 10 * m, cfg), out)
    torch.testing.assert_close(out[0, :3], torch.tensor([3.0, -4.0, 12.0]) / 13.0)
    torch.testing.assert_close(torch.linalg.vector_norm(out[:, 3:6], dim=-1), torch.ones(2))
    assert out[:, 6:].tolist() == [[1.0, 1.0], [1.0, 1.0]]


def test_ft_below_epsilon_is_zero_with_flag_off_and_zero_vector_has_no_nan():
    cfg = ModelConfig(force_epsilon=0.5, moment_epsilon=0.02)
    f = torch.tensor([[0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 2.0]])
    m = torch.tensor([[0.0, 0.01, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    out = ft_directions(f, m, cfg)
    assert not torch.isnan(out).any()
    assert out[0].tolist() == [0.0] * 8
    assert out[1].tolist() == [0.0] * 8
    assert out[2].tolist() == [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]


# -- heads ---------------------------------------------------------------------------------------

def test_every_head_has_the_expected_shape(batch):
    model = _model()
    cfg = model.cfg
    with torch.no_grad():
        assert model.features(batch["img_i"], batch["ft_i"]).shape == (B, cfg.head_hidden)
        assert model.delta(batch["img_i"], batch["ft_i"]).shape == (B, 6)
        assert model(batch["img_i"], batch["ft_i"]).shape == (B, 6)
        assert model.relation(batch["img_i"], batch["ft_i"], batch["img_k"], batch["ft_k"]).shape == (B, 6)
        assert model.query(batch["img_i"]).shape == (B, cfg.projection_dim)
        assert model.key(batch["img_i"]).shape == (B, cfg.projection_dim)
        assert model.contrastive_loss(batch["img_i"], batch["img_k"]).shape == ()


def test_relation_with_one_goal_image_matches_batched_pairs(batch):
    model = _model().eval()
    with torch.no_grad():
        goal_img, goal_ft = batch["img_k"][:1], batch["ft_k"][:1]
        single = model.relation(batch["img_i"], batch["ft_i"], goal_img, goal_ft)
        paired = model.relation(batch["img_i"], batch["ft_i"], goal_img.expand(B, -1, -1, -1), goal_ft.expand(B, -1))
    torch.testing.assert_close(single, paired, atol=1e-5, rtol=1e-4)


# -- gradients -----------------------------------------------------------------------------------

def _losses(model: InsertionNet, batch) -> dict[str, Callable[[], torch.Tensor]]:
    b = batch
    return {
        "delta": lambda: model.delta(b["img_i"], b["ft_i"]).square().mean(),
        "relation": lambda: model.relation(b["img_i"], b["ft_i"], b["img_k"], b["ft_k"]).square().mean(),
        "contrastive": lambda: model.contrastive_loss(b["img_i"], b["img_k"]),
    }


@pytest.mark.parametrize("name", ["delta", "relation", "contrastive"])
def test_each_loss_alone_reaches_the_backbone(batch, name):
    model = _model()
    model.zero_grad(set_to_none=True)
    _losses(model, batch)[name]().backward()
    for p in (model.backbone.conv1.weight, model.backbone.layer4[1].conv2.weight):
        assert p.grad is not None and float(p.grad.abs().sum()) > 0.0
    assert all(p.grad is None for p in model.key_encoder_parameters())


def test_key_encoder_is_frozen_and_separate(batch):
    model = _model()
    keys = list(model.key_encoder_parameters())
    assert keys and not any(p.requires_grad for p in keys)
    trainable = {id(p) for p in model.trainable_parameters()}
    assert trainable.isdisjoint(id(p) for p in keys)
    assert {id(p) for p in model.backbone.parameters()} <= trainable
    model.contrastive_loss(batch["img_i"], batch["img_k"]).backward()
    assert all(p.grad is None for p in keys)


# -- momentum encoder ----------------------------------------------------------------------------

def test_momentum_update_is_exact_polyak_average():
    model = _model(momentum=0.9)
    with torch.no_grad():  # make query and key differ, parameters and BN statistics alike
        for p in list(model.backbone.parameters()) + list(model.projection.parameters()):
            p.add_(torch.randn_like(p) * 0.1)
        for buf in model.backbone.buffers():
            buf.add_(1)
    query = [p.detach().clone() for p in list(model.backbone.parameters()) + list(model.projection.parameters())]
    key = [p.detach().clone() for p in model.key_encoder_parameters()]
    model.momentum_update()
    after = list(model.key_encoder_parameters())
    assert len(after) == len(query) == len(key)
    for k_new, k_old, q in zip(after, key, query):
        torch.testing.assert_close(k_new, 0.9 * k_old + 0.1 * q, atol=1e-7, rtol=0)
        assert not torch.allclose(k_new, q)  # the difference is visible
    for k_buf, q_buf in zip(model.key_backbone.buffers(), model.backbone.buffers(), strict=True):
        assert torch.equal(k_buf, q_buf)


# -- InfoNCE ---------------------------------------------------------------------------------------

def test_infonce_is_log_batch_when_all_embeddings_are_identical(batch):
    model = _model().eval()
    same = batch["img_i"][:1].expand(B, -1, -1, -1)
    with torch.no_grad():
        loss = model.contrastive_loss(same, same)
    assert float(loss) == pytest.approx(math.log(B), abs=1e-5)


def test_infonce_learns_to_match_pairs():
    torch.manual_seed(0)
    n = 8
    g = torch.Generator().manual_seed(1)
    # Distinct smooth scenes; each view is the scene plus its own pixel noise.
    scenes = F.interpolate(torch.rand(n, 6, 4, 4, generator=g), size=(SIZE, SIZE), mode="bilinear")

    def view() -> torch.Tensor:
        return (scenes + 0.05 * torch.randn(scenes.shape, generator=g)).clamp(0, 1)

    model = _model()
    opt = torch.optim.Adam(model.trainable_parameters(), lr=1e-3)
    a, b = view(), view()  # fixed evaluation views, so before and after differ only by training
    with torch.no_grad():
        # Query and key encoders start as copies, so matched < shuffled already; training must
        # still push the matched loss well down.
        before = float(model.contrastive_loss(a, b))
    for _ in range(8):
        loss = model.contrastive_loss(view(), view())
        opt.zero_grad()
        loss.backward()
        opt.step()
        model.momentum_update()
    with torch.no_grad():
        matched = float(model.contrastive_loss(a, b))
        shuffled = float(model.contrastive_loss(a, b.roll(1, dims=0)))
    assert matched < 0.5 * before, (before, matched)
    assert matched < shuffled, (matched, shuffled)


def test_zoom_doubles_the_trunks_input_and_nothing_else():
    plain, zoomed = InsertionNet(ModelConfig()), InsertionNet(ModelConfig(zoom=2.0))
    assert plain.backbone.conv1.in_channels == 6 and zoomed.backbone.conv1.in_channels == 12
    # every other weight has the plain network's shape, so only the first convolution costs more
    a, b = plain.state_dict(), zoomed.state_dict()
    assert a.keys() == b.keys()
    assert [k for k in a if a[k].shape != b[k].shape] == ["backbone.conv1.weight", "key_backbone.conv1.weight"]
    out = zoomed.delta(torch.rand(2, 12, 32, 32), torch.zeros(2, 6))
    assert out.shape == (2, 6) and torch.isfinite(out).all()
    with pytest.raises(RuntimeError):  # a zoomed network is not given plain views
        zoomed.delta(torch.rand(2, 6, 32, 32), torch.zeros(2, 6))
    for bad in (0.5, 9.0):
        with pytest.raises(ValueError, match="zoom"):
            ModelConfig(zoom=bad)
