"""DFNet, the TransCG baseline (module names match TransCG's models/DFNet.py, current version:
DUC upsampling, 1x1 final conv, no final ReLU)."""
from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F

from .config import DFNetConfig
from .hdcnet import apply_batchnorm_eps, batchnorm_eps


def conv_bn_relu(cin: int, cout: int, stride: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride, 1), nn.BatchNorm2d(cout), nn.ReLU(True))


class DenseBlock(nn.Module):
    """L layers; layer i sees the block input (in + 1 channels: features + depth) and all earlier
    layer outputs (k each); the block returns the last layer's k channels."""

    def __init__(self, cin: int, L: int, k: int):
        super().__init__()
        self.layers = nn.ModuleList(
            nn.Sequential(nn.Conv2d(cin + 1 + i * k, 4 * k, 1), nn.BatchNorm2d(4 * k), nn.ReLU(True),
                          nn.Conv2d(4 * k, k, 3, 1, 1), nn.BatchNorm2d(k), nn.ReLU(True)) for i in range(L))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        feats = [x]
        h = x
        for layer in self.layers:
            h = layer(torch.cat(feats, dim=1))
            feats.append(h)
        return h


class DUC(nn.Module):
    def __init__(self, cin: int, cout: int, r: int = 2):
        super().__init__()
        self.layer = conv_bn_relu(cin, cout * r * r)
        self.pixel_shuffle = nn.PixelShuffle(r)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.pixel_shuffle(self.layer(x))


class DFNet(nn.Module):
    def __init__(self, cfg: DFNetConfig):
        super().__init__()
        cfg.validate()
        self.cfg = cfg
        c, L, k = cfg.hidden, cfg.L, cfg.k
        self.first = conv_bn_relu(cfg.in_channels, c, 2)
        for name, last_stride in (("dense1s", 1), ("dense1", 2), ("dense2s", 1), ("dense2", 2), ("dense3s", 1),
                                  ("dense3", 2), ("dense4", 1)):
            setattr(self, f"{name}_conv1", conv_bn_relu(c, c))
            setattr(self, name, DenseBlock(c, L, k))
            setattr(self, f"{name}_conv2", conv_bn_relu(k, c, last_stride))
        for i in range(1, 5):
            setattr(self, f"updense{i}_conv", conv_bn_relu(c if i == 1 else 2 * c, c))
            setattr(self, f"updense{i}", DenseBlock(c, L, k))
            setattr(self, f"updense{i}_duc", DUC(k, c, 2))
        self.final = nn.Sequential(nn.Conv2d(c, c, 3, 1, 1), nn.BatchNorm2d(c), nn.ReLU(True), nn.Conv2d(c, 1, 1))
        if cfg.bn_eps:
            apply_batchnorm_eps(self, cfg.bn_eps)

    def config_with_eps(self) -> DFNetConfig:
        cfg = DFNetConfig.from_dict(self.cfg.to_dict())
        cfg.bn_eps = batchnorm_eps(self)
        return cfg

    def _stage(self, name: str, h: torch.Tensor, d: torch.Tensor) -> torch.Tensor:
        h = getattr(self, f"{name}_conv1")(h)
        h = getattr(self, name)(torch.cat([h, d], dim=1))
        return getattr(self, f"{name}_conv2")(h)

    def forward(self, rgb: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        """rgb (N,3,H,W), depth (N,H,W) -> (N,H,W). Depth is subsampled by nearest (every 2nd pixel).
        Upstream only runs sizes divisible by 16 (skips join at 1/2..1/16); other sizes are padded
        with zeros at the bottom/right to the next multiple of 16 and the output cropped back."""
        n, hh, ww = depth.shape
        pad = (0, (16 - ww % 16) % 16, 0, (16 - hh % 16) % 16)
        rgb = F.pad(rgb, pad)
        d0 = F.pad(depth.view(n, 1, hh, ww), pad)
        h = self.first(torch.cat([rgb, d0], dim=1))
        d1 = F.interpolate(d0, scale_factor=0.5, mode="nearest")
        s1 = self._stage("dense1s", h, d1)
        h = self._stage("dense1", h, d1)
        d2 = F.interpolate(d1, scale_factor=0.5, mode="nearest")
        s2 = self._stage("dense2s", h, d2)
        h = self._stage("dense2", h, d2)
        d3 = F.interpolate(d2, scale_factor=0.5, mode="nearest")
        s3 = self._stage("dense3s", h, d3)
        h = self._stage("dense3", h, d3)
        d4 = F.interpolate(d3, scale_factor=0.5, mode="nearest")
        h = self._stage("dense4", h, d4)
        h = self.updense1_duc(self.updense1(torch.cat([self.updense1_conv(h), d4], 1)))
        h = self.updense2_duc(self.updense2(torch.cat([self.updense2_conv(torch.cat([h, s3], 1)), d3], 1)))
        h = self.updense3_duc(self.updense3(torch.cat([self.updense3_conv(torch.cat([h, s2], 1)), d2], 1)))
        h = self.updense4_duc(self.updense4(torch.cat([self.updense4_conv(torch.cat([h, s1], 1)), d1], 1)))
        return self.final(h)[:, 0, :hh, :ww]
