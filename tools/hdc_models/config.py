"""Model configurations: every field stored in a weights file's config_json.

Field names and defaults follow the weights format v1 in the project's interfaces (hdcnet/tdcnet)
and the paper size (320x240). Widths are free so reduced test variants can be built.
"""
from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from typing import Dict, List


class ConfigError(ValueError):
    """A configuration that no model can be built from."""


@dataclass
class HDCNetConfig:
    smfm: bool = True
    btmfm: bool = True
    in_chans: int = 4
    patch_size: int = 2
    embed_dim: int = 24
    depths: List[int] = field(default_factory=lambda: [2, 2, 6, 2])
    num_heads: List[int] = field(default_factory=lambda: [3, 6, 12, 24])
    window_size: int = 7
    mlp_ratio: int = 4
    resnet_widths: List[int] = field(default_factory=lambda: [24, 48, 96, 192])
    resnet_blocks: List[int] = field(default_factory=lambda: [2, 2, 2, 2])
    decoder_width: int = 128
    head_width: int = 64
    btmfm_heads: int = 8
    btmfm_mlp_ratio: int = 4
    smfm_reduction: int = 8
    smfm_branches: int = 4
    mamba_d_state: int = 16
    mamba_d_conv: int = 4
    mamba_expand: int = 2
    mamba_dt_rank: int = 12
    mamba_residual: bool = False
    train_width: int = 320
    train_height: int = 240
    provenance: str = ""
    # BatchNorm module prefix -> eps. Empty means "the upstream rule" (see hdcnet.py); filled from
    # the instantiated modules when weights are written.
    bn_eps: Dict[str, float] = field(default_factory=dict)

    def stage_dims(self) -> List[int]:
        return [self.embed_dim * 2**i for i in range(len(self.depths))]

    def validate(self) -> None:
        n = len(self.depths)
        if n != 4 or len(self.num_heads) != 4 or len(self.resnet_widths) != 4 or len(self.resnet_blocks) != 4:
            raise ConfigError("depths, num_heads, resnet_widths and resnet_blocks must each have 4 entries")
        dims = self.stage_dims()
        if list(self.resnet_widths) != dims:
            raise ConfigError(
                f"resnet_widths {list(self.resnet_widths)} must equal the Swin stage widths {dims} "
                "(the branches are fused by addition)")
        for d, h in zip(dims, self.num_heads):
            if h < 1 or d % h != 0:
                raise ConfigError(f"stage width {d} is not divisible by its head count {h}")
        if self.btmfm and dims[3] % self.btmfm_heads != 0:
            raise ConfigError(f"stage-4 width {dims[3]} is not divisible by btmfm_heads {self.btmfm_heads}")
        for name in ("in_chans", "patch_size", "embed_dim", "window_size", "mlp_ratio", "decoder_width",
                     "head_width", "btmfm_heads", "btmfm_mlp_ratio", "smfm_reduction", "smfm_branches",
                     "mamba_d_state", "mamba_d_conv", "mamba_expand", "mamba_dt_rank"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"config field {name} must be >= 1, got {getattr(self, name)}")
        if any(int(d) < 1 for d in self.depths) or any(int(b) < 1 for b in self.resnet_blocks):
            raise ConfigError("depths and resnet_blocks entries must be >= 1")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=False)

    @staticmethod
    def default_dt_rank(dim: int) -> int:
        return math.ceil(dim / 16)

    @classmethod
    def from_dict(cls, d: dict) -> "HDCNetConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ConfigError(f"unknown hdcnet config fields: {', '.join(unknown)}")
        return cls(**d)


@dataclass
class DFNetConfig:
    in_channels: int = 4
    hidden: int = 64
    L: int = 5
    k: int = 12
    train_width: int = 320
    train_height: int = 240
    provenance: str = ""
    bn_eps: Dict[str, float] = field(default_factory=dict)

    def validate(self) -> None:
        for name in ("in_channels", "hidden", "L", "k"):
            if int(getattr(self, name)) < 1:
                raise ConfigError(f"config field {name} must be >= 1, got {getattr(self, name)}")

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=False)

    @classmethod
    def from_dict(cls, d: dict) -> "DFNetConfig":
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(d) - names)
        if unknown:
            raise ConfigError(f"unknown dfnet config fields: {', '.join(unknown)}")
        return cls(**d)
