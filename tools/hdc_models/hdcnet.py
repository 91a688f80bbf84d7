"""HDCNet = TDCNet + SMFM (stages 1-3) + BTMFM (stage 4); with both off it is exactly TDCNet."""
from __future__ import annotations

from typing import Dict

import torch
import torch.nn as nn

from .config import ConfigError, HDCNetConfig
from .decoder import TDCDecoder
from .fusion import BTMFM, SMFM
from .resnet import DepthResNet
from .swin import SwinEncoder


def batchnorm_eps(model: nn.Module) -> Dict[str, float]:
    return {name: float(m.eps) for name, m in model.named_modules() if isinstance(m, nn.modules.batchnorm._BatchNorm)}


def apply_batchnorm_eps(model: nn.Module, eps: Dict[str, float]) -> None:
    """Set each BatchNorm's eps from a config's bn_eps map, which must name exactly the model's BNs."""
    have = batchnorm_eps(model)
    missing = sorted(set(have) - set(eps))
    unknown = sorted(set(eps) - set(have))
    if missing or unknown:
        raise ConfigError(f"bn_eps does not match the model's BatchNorms: missing {missing[:5]}, unknown {unknown[:5]}")
    modules = dict(model.named_modules())
    for name, value in eps.items():
        if not float(value) > 0:
            raise ConfigError(f"bn_eps[{name}] must be > 0, got {value}")
        modules[name].eps = float(value)


# ceil(49 / 16) = 4: the smallest stage-4 map that the decoder's 7x7 reflect padding accepts.
MIN_INPUT_SIZE = 49


class HDCNet(nn.Module):
    def __init__(self, cfg: HDCNetConfig):
        super().__init__()
        cfg.validate()
        self.cfg = cfg
        dims = cfg.stage_dims()
        self.resnet = DepthResNet(list(cfg.resnet_widths), list(cfg.resnet_blocks))
        self.encoder = SwinEncoder(cfg.in_chans, cfg.patch_size, cfg.embed_dim, list(cfg.depths),
                                   list(cfg.num_heads), cfg.window_size, cfg.mlp_ratio)
        if cfg.smfm:
            self.smfm = nn.ModuleList(SMFM(dims[i], cfg.smfm_reduction, cfg.smfm_branches) for i in range(3))
        if cfg.btmfm:
            self.btmfm = BTMFM(dims[3], cfg)
        self.decoder = TDCDecoder(dims, cfg.decoder_width, cfg.head_width)
        hw = cfg.head_width
        self.final = nn.Sequential(nn.Conv2d(hw, hw, 3, 1, 1), nn.BatchNorm2d(hw, eps=float(hw)), nn.ReLU(True),
                                   nn.Conv2d(hw, 1, 3, 1, 1), nn.ReLU(True))
        if cfg.bn_eps:
            apply_batchnorm_eps(self, cfg.bn_eps)

    def config_with_eps(self) -> HDCNetConfig:
        cfg = HDCNetConfig.from_dict(self.cfg.to_dict())
        cfg.bn_eps = batchnorm_eps(self)
        return cfg

    def forward(self, rgb: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        """rgb (N,3,H,W) in [0,1], depth (N,H,W) metres -> (N,H,W) metres."""
        n, h, w = depth.shape
        if min(h, w) < MIN_INPUT_SIZE:
            raise ValueError(f"input {h}x{w} is too small: the 7x7 reflect-padded convolutions of the decoder "
                             f"need at least 4x4 at 1/16 scale, i.e. an input of at least {MIN_INPUT_SIZE}x{MIN_INPUT_SIZE}")
        d = depth.view(n, 1, h, w)
        fd = self.resnet(d)
        fr = self.encoder(torch.cat([rgb, d], dim=1))
        fused = []
        for i in range(4):
            if i < 3 and self.cfg.smfm:
                fused.append(self.smfm[i](fr[i], fd[i]))
            elif i == 3 and self.cfg.btmfm:
                fused.append(self.btmfm(fr[3], fd[3]))
            else:
                fused.append(fr[i] + fd[i])
        return self.final(self.decoder(fused, h, w)).view(n, h, w)
