"""Swin Transformer encoder of the RGB-D branch (module names match TDCNet's `encoder.`).

Differences from the classification Swin: ReLU in the MLPs, patch merging at the start of
stages 2-4, every stage's raw tokens returned as NCHW, and padding so any input size works
(right/bottom zeros to the patch size, to even size before merging, and to the window size
after norm1 in each block; the shift mask is built on the padded grid).
"""
from __future__ import annotations

from typing import List, Optional

import torch
import torch.nn as nn
import torch.nn.functional as F


def relative_position_index(ws: int) -> torch.Tensor:
    """Index into the (2ws-1)^2 bias table for every (query, key) pair of a ws x ws window."""
    rows = torch.arange(ws).repeat_interleave(ws)  # row-major token order
    cols = torch.arange(ws).repeat(ws)
    d_row = rows[:, None] - rows[None, :] + (ws - 1)
    d_col = cols[:, None] - cols[None, :] + (ws - 1)
    return d_row * (2 * ws - 1) + d_col


def to_windows(x: torch.Tensor, ws: int) -> torch.Tensor:
    """(B, H, W, C) with H, W multiples of ws -> (B * nW, ws*ws, C), windows in row-major order."""
    b, h, w, c = x.shape
    x = x.view(b, h // ws, ws, w // ws, ws, c).permute(0, 1, 3, 2, 4, 5)
    return x.reshape(-1, ws * ws, c)


def from_windows(win: torch.Tensor, ws: int, b: int, h: int, w: int) -> torch.Tensor:
    c = win.shape[-1]
    x = win.view(b, h // ws, w // ws, ws, ws, c).permute(0, 1, 3, 2, 4, 5)
    return x.reshape(b, h, w, c)


def shift_mask(hp: int, wp: int, ws: int, shift: int) -> torch.Tensor:
    """(nW, N, N) additive mask: -100 between tokens that came from different regions after the shift."""
    region = torch.zeros(1, hp, wp, 1)
    label = 0
    for hs in (slice(0, -ws), slice(-ws, -shift), slice(-shift, None)):
        for wsl in (slice(0, -ws), slice(-ws, -shift), slice(-shift, None)):
            region[:, hs, wsl, :] = label
            label += 1
    r = to_windows(region, ws).squeeze(-1)  # (nW, N)
    diff = r[:, None, :] - r[:, :, None]
    return torch.where(diff != 0, torch.tensor(-100.0), torch.tensor(0.0))


class WindowAttention(nn.Module):
    def __init__(self, dim: int, ws: int, heads: int):
        super().__init__()
        self.dim, self.ws, self.heads = dim, ws, heads
        self.scale = (dim // heads) ** -0.5
        self.relative_position_bias_table = nn.Parameter(torch.zeros((2 * ws - 1) ** 2, heads))
        self.register_buffer("relative_position_index", relative_position_index(ws))
        self.qkv = nn.Linear(dim, 3 * dim, bias=True)
        self.proj = nn.Linear(dim, dim)

    def forward(self, x: torch.Tensor, mask: Optional[torch.Tensor]) -> torch.Tensor:
        bw, n, c = x.shape
        qkv = self.qkv(x).reshape(bw, n, 3, self.heads, c // self.heads).permute(2, 0, 3, 1, 4)
        q, k, v = qkv[0] * self.scale, qkv[1], qkv[2]
        attn = q @ k.transpose(-2, -1)
        bias = self.relative_position_bias_table[self.relative_position_index.reshape(-1)]
        attn = attn + bias.view(n, n, self.heads).permute(2, 0, 1).unsqueeze(0)
        if mask is not None:
            nw = mask.shape[0]
            attn = attn.view(bw // nw, nw, self.heads, n, n) + mask[None, :, None]
            attn = attn.view(bw, self.heads, n, n)
        attn = attn.softmax(dim=-1)
        return self.proj((attn @ v).transpose(1, 2).reshape(bw, n, c))


class Mlp(nn.Module):
    def __init__(self, dim: int, hidden: int, act: type = nn.ReLU):
        super().__init__()
        self.fc1 = nn.Linear(dim, hidden)
        self.act = act()
        self.fc2 = nn.Linear(hidden, dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc2(self.act(self.fc1(x)))


class SwinBlock(nn.Module):
    def __init__(self, dim: int, heads: int, ws: int, shift: int, mlp_ratio: int):
        super().__init__()
        self.ws, self.shift = ws, shift
        self.norm1 = nn.LayerNorm(dim)
        self.attn = WindowAttention(dim, ws, heads)
        self.norm2 = nn.LayerNorm(dim)
        self.mlp = Mlp(dim, dim * mlp_ratio, nn.ReLU)

    def forward(self, x: torch.Tensor, h: int, w: int, mask: Optional[torch.Tensor]) -> torch.Tensor:
        b, _, c = x.shape
        ws = self.ws
        t = self.norm1(x).view(b, h, w, c)
        pad_b, pad_r = (ws - h % ws) % ws, (ws - w % ws) % ws
        t = F.pad(t, (0, 0, 0, pad_r, 0, pad_b))
        hp, wp = h + pad_b, w + pad_r
        if self.shift > 0:
            t = torch.roll(t, shifts=(-self.shift, -self.shift), dims=(1, 2))
        t = from_windows(self.attn(to_windows(t, ws), mask if self.shift > 0 else None), ws, b, hp, wp)
        if self.shift > 0:
            t = torch.roll(t, shifts=(self.shift, self.shift), dims=(1, 2))
        x = x + t[:, :h, :w, :].reshape(b, h * w, c)
        return x + self.mlp(self.norm2(x))


class PatchMerging(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.reduction = nn.Linear(4 * dim, 2 * dim, bias=False)
        self.norm = nn.LayerNorm(4 * dim)

    def forward(self, x: torch.Tensor, h: int, w: int) -> torch.Tensor:
        b, _, c = x.shape
        x = x.view(b, h, w, c)
        x = F.pad(x, (0, 0, 0, w % 2, 0, h % 2))
        x = torch.cat([x[:, 0::2, 0::2], x[:, 1::2, 0::2], x[:, 0::2, 1::2], x[:, 1::2, 1::2]], dim=-1)
        return self.reduction(self.norm(x.reshape(b, -1, 4 * c)))


class SwinStage(nn.Module):
    def __init__(self, dim: int, depth: int, heads: int, ws: int, mlp_ratio: int, merge_from: Optional[int]):
        super().__init__()
        self.ws = ws
        self.shift = ws // 2
        self.blocks = nn.ModuleList(
            SwinBlock(dim, heads, ws, 0 if i % 2 == 0 else ws // 2, mlp_ratio) for i in range(depth))
        self.downsample = PatchMerging(merge_from) if merge_from is not None else None

    def forward(self, x: torch.Tensor, h: int, w: int):
        if self.downsample is not None:
            x = self.downsample(x, h, w)
            h, w = (h + 1) // 2, (w + 1) // 2
        hp = -(-h // self.ws) * self.ws
        wp = -(-w // self.ws) * self.ws
        mask = shift_mask(hp, wp, self.ws, self.shift).to(x.dtype) if len(self.blocks) > 1 else None
        for blk in self.blocks:
            x = blk(x, h, w, mask)
        return x, h, w


class PatchEmbed(nn.Module):
    def __init__(self, patch: int, in_chans: int, dim: int):
        super().__init__()
        self.patch = patch
        self.proj = nn.Conv2d(in_chans, dim, kernel_size=patch, stride=patch)
        self.norm = nn.LayerNorm(dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        p = self.patch
        h, w = x.shape[-2:]
        x = F.pad(x, (0, (p - w % p) % p, 0, (p - h % p) % p))
        x = self.proj(x)
        b, c, hh, ww = x.shape
        x = self.norm(x.flatten(2).transpose(1, 2))
        return x.transpose(1, 2).reshape(b, c, hh, ww)


class SwinEncoder(nn.Module):
    def __init__(self, in_chans: int, patch: int, embed_dim: int, depths: List[int], heads: List[int],
                 ws: int, mlp_ratio: int):
        super().__init__()
        self.patch_embed = PatchEmbed(patch, in_chans, embed_dim)
        dims = [embed_dim * 2**i for i in range(len(depths))]
        self.layers = nn.ModuleList(
            SwinStage(dims[i], depths[i], heads[i], ws, mlp_ratio, dims[i - 1] if i > 0 else None)
            for i in range(len(depths)))
        # Present in upstream checkpoints, unused by the depth-completion forward pass.
        self.norm = nn.LayerNorm(dims[-1])
        self.head = nn.Linear(dims[-1], 1000)

    def forward(self, x: torch.Tensor) -> List[torch.Tensor]:
        x = self.patch_embed(x)
        b, c, h, w = x.shape
        x = x.flatten(2).transpose(1, 2)
        outs = []
        for layer in self.layers:
            x, h, w = layer(x, h, w)
            outs.append(x.view(b, h, w, -1).permute(0, 3, 1, 2).contiguous())
        return outs
