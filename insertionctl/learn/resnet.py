"""ResNet18 (He et al. 2016) in plain torch, with torchvision's parameter and buffer names.

Matching names lets `load_torchvision_weights` take a torchvision `resnet18` state_dict as is,
so ImageNet weights can be used wherever they are on disk; nothing here downloads anything.
"""

from __future__ import annotations

from collections.abc import Mapping

import torch
from torch import nn

FEATURE_DIM = 512  # channels of layer4, and so the length of the pooled feature


def _conv3x3(c_in: int, c_out: int, stride: int = 1) -> nn.Conv2d:
    return nn.Conv2d(c_in, c_out, kernel_size=3, stride=stride, padding=1, bias=False)


class BasicBlock(nn.Module):
    """Two 3x3 convolutions with an identity (or 1x1 projection) shortcut."""

    def __init__(self, c_in: int, c_out: int, stride: int = 1):
        super().__init__()
        # Attribute order fixes state_dict order; it follows torchvision's.
        self.conv1 = _conv3x3(c_in, c_out, stride)
        self.bn1 = nn.BatchNorm2d(c_out)
        self.relu = nn.ReLU(inplace=True)
        self.conv2 = _conv3x3(c_out, c_out)
        self.bn2 = nn.BatchNorm2d(c_out)
        self.downsample: nn.Module | None = None
        if stride != 1 or c_in != c_out:
            self.downsample = nn.Sequential(
                nn.Conv2d(c_in, c_out, kernel_size=1, stride=stride, bias=False),
                nn.BatchNorm2d(c_out),
            )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        shortcut = x if self.downsample is None else self.downsample(x)
        y = self.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        return self.relu(y + shortcut)


class ResNet18(nn.Module):
    """ResNet18; `num_classes=None` makes `fc` an Identity, so forward gives the (B, 512) pooled feature."""

    def __init__(self, in_channels: int = 3, num_classes: int | None = 1000):
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, 64, kernel_size=7, stride=2, padding=3, bias=False)
        self.bn1 = nn.BatchNorm2d(64)
        self.relu = nn.ReLU(inplace=True)
        self.maxpool = nn.MaxPool2d(kernel_size=3, stride=2, padding=1)
        self.layer1 = self._stage(64, 64, stride=1)
        self.layer2 = self._stage(64, 128, stride=2)
        self.layer3 = self._stage(128, 256, stride=2)
        self.layer4 = self._stage(256, 512, stride=2)
        self.avgpool = nn.AdaptiveAvgPool2d(1)
        self.fc: nn.Module = nn.Identity() if num_classes is None else nn.Linear(FEATURE_DIM, num_classes)
        self._init_weights()

    @staticmethod
    def _stage(c_in: int, c_out: int, stride: int) -> nn.Sequential:
        return nn.Sequential(BasicBlock(c_in, c_out, stride), BasicBlock(c_out, c_out))

    def _init_weights(self) -> None:
        for m in self.modules():
            if isinstance(m, nn.Conv2d):
                nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
            elif isinstance(m, nn.BatchNorm2d):
                nn.init.ones_(m.weight)
                nn.init.zeros_(m.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.maxpool(self.relu(self.bn1(self.conv1(x))))
        x = self.layer4(self.layer3(self.layer2(self.layer1(x))))
        return self.fc(torch.flatten(self.avgpool(x), 1))


def resnet18_features(in_channels: int = 6) -> ResNet18:
    """The trunk phi: ResNet18 with `fc` replaced by Identity, mapping (B, C, H, W) to (B, 512).

    Its state_dict is torchvision's resnet18 keys less `fc.weight` and `fc.bias`.
    """
    return ResNet18(in_channels=in_channels, num_classes=None)


def load_torchvision_weights(model: ResNet18, state_dict: Mapping[str, torch.Tensor]) -> list[str]:
    """Load a torchvision resnet18 state_dict into `model`; returns the missing and unexpected keys.

    `fc.*` is ignored on both sides: the classifier is never wanted here. When the model takes
    k*3 input channels, the RGB `conv1.weight` is tiled k times and divided by k, so feeding the
    same image k times stacked gives exactly the pretrained response.
    """
    source = {k: v for k, v in state_dict.items() if not k.startswith("fc.")}
    w = source.get("conv1.weight")
    c_model = model.conv1.in_channels
    if w is not None and w.shape[1] != c_model:
        if c_model % w.shape[1] != 0:
            raise ValueError(f"cannot spread conv1.weight with {w.shape[1]} input channels over {c_model}")
        k = c_model // w.shape[1]
        source["conv1.weight"] = w.repeat(1, k, 1, 1) / k
    result = model.load_state_dict(source, strict=False)
    missing = [k for k in result.missing_keys if not k.startswith("fc.")]
    return missing + list(result.unexpected_keys)
