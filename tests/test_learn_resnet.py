"""ResNet18: torchvision-compatible names and sizes, and loading RGB weights into 6 channels."""

from __future__ import annotations

import pytest
import torch

from insertionctl.learn.resnet import ResNet18, load_torchvision_weights, resnet18_features

pytestmark = pytest.mark.usefixtures("torch_one_thread")


_BN = ("weight", "bias", "running_mean", "running_var", "num_batches_tracked")


def _bn(prefix: str) -> list[str]:
    return [f"{prefix}.{s}" for s in _BN]


def _block(prefix: str, downsample: bool) -> list[str]:
    keys = [f"{prefix}.conv1.weight", *_bn(f"{prefix}.bn1"), f"{prefix}.conv2.weight", *_bn(f"{prefix}.bn2")]
    if downsample:
        keys += [f"{prefix}.downsample.0.weight", *_bn(f"{prefix}.downsample.1")]
    return keys


# torchvision resnet18().state_dict() keys in order: 20 BatchNorms x 5 entries, 20 conv weights,
# fc weight and bias = 122 entries (102 without num_batches_tracked).
TORCHVISION_KEYS = [
    "conv1.weight", *_bn("bn1"),
    *_block("layer1.0", False), *_block("layer1.1", False),
    *_block("layer2.0", True), *_block("layer2.1", False),
    *_block("layer3.0", True), *_block("layer3.1", False),
    *_block("layer4.0", True), *_block("layer4.1", False),
    "fc.weight", "fc.bias",
]


def test_state_dict_keys_match_torchvision():
    keys = list(ResNet18(3, 1000).state_dict())
    assert len(TORCHVISION_KEYS) == 122
    assert keys == TORCHVISION_KEYS
    assert len([k for k in keys if not k.endswith("num_batches_tracked")]) == 102
    for name in ("layer2.0.downsample.0.weight", "layer4.1.bn2.running_var", "layer3.0.downsample.1.bias"):
        assert name in keys


def test_shapes_and_parameter_count_match_torchvision():
    sd = ResNet18(3, 1000).state_dict()
    assert sd["conv1.weight"].shape == (64, 3, 7, 7)
    assert sd["layer2.0.downsample.0.weight"].shape == (128, 64, 1, 1)
    assert sd["layer4.1.conv2.weight"].shape == (512, 512, 3, 3)
    assert sd["fc.weight"].shape == (1000, 512)
    assert sum(p.numel() for p in ResNet18(3, 1000).parameters()) == 11_689_512


def test_features_trunk_has_no_fc_and_gives_512():
    model = resnet18_features(6).eval()
    assert model.conv1.weight.shape == (64, 6, 7, 7)
    assert set(model.state_dict()) == {k for k in TORCHVISION_KEYS if not k.startswith("fc.")}
    with torch.no_grad():
        assert model(torch.rand(2, 6, 32, 32)).shape == (2, 512)


def _synthetic_torchvision_state_dict() -> dict[str, torch.Tensor]:
    torch.manual_seed(0)
    sd = ResNet18(3, 1000).state_dict()
    # Non-trivial BN statistics, so a wrong buffer mapping would show.
    for k, v in sd.items():
        if k.endswith("running_mean"):
            sd[k] = torch.randn_like(v) * 0.1
        elif k.endswith("running_var"):
            sd[k] = torch.rand_like(v) + 0.5
    return sd


def test_six_channel_loading_tiles_and_halves_conv1():
    sd = _synthetic_torchvision_state_dict()
    six = resnet18_features(6)
    assert load_torchvision_weights(six, sd) == []
    torch.testing.assert_close(six.conv1.weight[:, :3], sd["conv1.weight"] / 2)
    torch.testing.assert_close(six.conv1.weight[:, 3:], sd["conv1.weight"] / 2)
    torch.testing.assert_close(six.layer4[1].bn2.running_var, sd["layer4.1.bn2.running_var"])

    three = resnet18_features(3)
    assert load_torchvision_weights(three, sd) == []
    x = torch.rand(2, 3, 32, 32)
    with torch.no_grad():
        torch.testing.assert_close(six.eval()(torch.cat([x, x], dim=1)), three.eval()(x), atol=1e-5, rtol=1e-4)


def test_loading_reports_missing_and_unexpected_keys():
    sd = _synthetic_torchvision_state_dict()
    del sd["layer1.0.conv1.weight"]
    sd["extra.weight"] = torch.zeros(1)
    report = load_torchvision_weights(resnet18_features(6), sd)
    assert sorted(report) == ["extra.weight", "layer1.0.conv1.weight"]
