"""HDCNet fusion modules (the paper's SMFM and BTMFM; no public code, decisions are config fields).

Parameter names (what weights files hold under `smfm.<i>.` and `btmfm.`):
  SMFM (one per modality m in {rgb, depth}):
    <m>.branches.<k>.weight/bias   Linear(C, max(1, C // smfm_reduction)), k < smfm_branches
    <m>.excite.weight/bias         Linear(smfm_branches * that, C)
  BTMFM:
    smfm.*                          an SMFM as above
    attn.in_proj_weight/bias        (3C, C)/(3C,)   nn.MultiheadAttention, q|k|v stacked
    attn.out_proj.weight/bias       (C, C)/(C,)
    norm1.weight/bias, norm2.weight/bias   LayerNorm(C), eps 1e-5
    mamba.in_proj.weight            (2*E, C), no bias, rows [0,E) -> x, [E,2E) -> z, E = expand*C
    mamba.conv1d.weight/bias        (E, 1, d_conv)/(E,) depthwise, causal
    mamba.x_proj.weight             (dt_rank + 2*d_state, E), no bias, rows dt | B | C
    mamba.dt_proj.weight/bias       (E, dt_rank)/(E,)
    mamba.A_log                     (E, d_state), A = -exp(A_log)
    mamba.D                         (E,)
    mamba.out_proj.weight           (C, E), no bias
    mlp.fc1.weight/bias, mlp.fc2.weight/bias   C -> btmfm_mlp_ratio*C -> C, exact (erf) GELU
"""
from __future__ import annotations

import torch
import torch.nn as nn
import torch.nn.functional as F

from .config import HDCNetConfig
from .swin import Mlp


class ChannelExcitation(nn.Module):
    """Multi-branch squeeze-and-excitation of one modality: returns e * F (per channel)."""

    def __init__(self, dim: int, reduction: int, branches: int):
        super().__init__()
        hidden = max(1, dim // reduction)
        self.branches = nn.ModuleList(nn.Linear(dim, hidden) for _ in range(branches))
        self.excite = nn.Linear(branches * hidden, dim)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        z = x.mean(dim=(2, 3))
        s = torch.cat([F.relu(b(z)) for b in self.branches], dim=1)
        e = torch.sigmoid(self.excite(s))
        return x * e[:, :, None, None]


class SMFM(nn.Module):
    def __init__(self, dim: int, reduction: int, branches: int):
        super().__init__()
        self.rgb = ChannelExcitation(dim, reduction, branches)
        self.depth = ChannelExcitation(dim, reduction, branches)

    def forward(self, fr: torch.Tensor, fd: torch.Tensor) -> torch.Tensor:
        return self.rgb(fr) + self.depth(fd)


def selective_scan(u, delta, A, B, C, D):
    """Sequential reference scan. u, delta: (b, E, L); A: (E, N); B, C: (b, N, L); D: (E,)."""
    b, e, length = u.shape
    h = u.new_zeros(b, e, A.shape[1])
    ys = []
    for t in range(length):
        dt = delta[:, :, t, None]  # (b, E, 1)
        h = torch.exp(dt * A) * h + dt * B[:, None, :, t] * u[:, :, t, None]
        ys.append((h * C[:, None, :, t]).sum(-1))
    return torch.stack(ys, dim=-1) + u * D[None, :, None]


class Mamba(nn.Module):
    """The Mamba block of mamba_simple (inference path, no state caching)."""

    def __init__(self, dim: int, d_state: int, d_conv: int, expand: int, dt_rank: int):
        super().__init__()
        inner = expand * dim
        self.inner, self.d_state, self.dt_rank = inner, d_state, dt_rank
        self.in_proj = nn.Linear(dim, 2 * inner, bias=False)
        self.conv1d = nn.Conv1d(inner, inner, d_conv, groups=inner, padding=d_conv - 1, bias=True)
        self.x_proj = nn.Linear(inner, dt_rank + 2 * d_state, bias=False)
        self.dt_proj = nn.Linear(dt_rank, inner, bias=True)
        self.A_log = nn.Parameter(torch.log(torch.arange(1, d_state + 1, dtype=torch.float32)).repeat(inner, 1))
        self.D = nn.Parameter(torch.ones(inner))
        self.out_proj = nn.Linear(inner, dim, bias=False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:  # (b, L, C)
        length = x.shape[1]
        xz = self.in_proj(x).transpose(1, 2)  # (b, 2E, L)
        u, z = xz.chunk(2, dim=1)
        u = F.silu(self.conv1d(u)[..., :length])
        proj = self.x_proj(u.transpose(1, 2))  # (b, L, R + 2N)
        dt, b_, c_ = torch.split(proj, [self.dt_rank, self.d_state, self.d_state], dim=-1)
        delta = F.softplus(self.dt_proj(dt)).transpose(1, 2)  # (b, E, L), bias inside softplus
        y = selective_scan(u, delta, -torch.exp(self.A_log), b_.transpose(1, 2), c_.transpose(1, 2), self.D)
        y = y * F.silu(z)
        return self.out_proj(y.transpose(1, 2))


class BTMFM(nn.Module):
    def __init__(self, dim: int, cfg: HDCNetConfig):
        super().__init__()
        self.residual = bool(cfg.mamba_residual)
        self.smfm = SMFM(dim, cfg.smfm_reduction, cfg.smfm_branches)
        self.attn = nn.MultiheadAttention(dim, cfg.btmfm_heads, batch_first=True)
        self.norm1 = nn.LayerNorm(dim)
        self.mamba = Mamba(dim, cfg.mamba_d_state, cfg.mamba_d_conv, cfg.mamba_expand, cfg.mamba_dt_rank)
        self.mlp = Mlp(dim, dim * cfg.btmfm_mlp_ratio, nn.GELU)
        self.norm2 = nn.LayerNorm(dim)

    def forward(self, fr: torch.Tensor, fd: torch.Tensor) -> torch.Tensor:
        b, c, h, w = fr.shape
        f = self.smfm(fr, fd).flatten(2).transpose(1, 2)  # (b, h*w, C), row-major tokens
        f = self.norm1(f + self.attn(f, f, f, need_weights=False)[0])
        m = self.mamba(f)
        f = f + m if self.residual else m
        f = self.norm2(f + self.mlp(f))
        return f.transpose(1, 2).reshape(b, c, h, w)
