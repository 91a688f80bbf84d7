"""The reference trainer's loss (the paper's training loss):

  L = masked MSE over M + lambda * mean over M' of (1 - cos(n(pred), n(GT)))

M = object mask AND GT >= 0.01 m; M' = M shrunk by one pixel with a 3x3 cross, so that no normal
uses an invalid neighbour. n() is the normal of the back-projected point cloud
(x = (u - cx) z / fx, y = (v - cy) z / fy, z) from forward differences and a cross product.
Means pool the pixels of the whole batch (as TransCG's masked losses do).
"""
from __future__ import annotations

from typing import Dict

import torch
import torch.nn.functional as F

GT_MIN = 0.01


def loss_mask(gt: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
    """M as a bool tensor (N,H,W)."""
    return (mask > 0) & (gt >= GT_MIN)


def shrink_cross(m: torch.Tensor) -> torch.Tensor:
    """M' (N,H,W): pixels whose 4-neighbours are in M too; the image border is outside."""
    out = m.clone()
    out[:, 1:, :] &= m[:, :-1, :]
    out[:, :-1, :] &= m[:, 1:, :]
    out[:, :, 1:] &= m[:, :, :-1]
    out[:, :, :-1] &= m[:, :, 1:]
    out[:, 0, :] = False
    out[:, -1, :] = False
    out[:, :, 0] = False
    out[:, :, -1] = False
    return out


def back_project(depth: torch.Tensor, intrinsics: torch.Tensor) -> torch.Tensor:
    """(N,H,W) depth, (N,4) fx, fy, cx, cy -> (N,3,H,W) camera points."""
    n, h, w = depth.shape
    v = torch.arange(h, dtype=depth.dtype, device=depth.device).view(1, h, 1)
    u = torch.arange(w, dtype=depth.dtype, device=depth.device).view(1, 1, w)
    fx, fy, cx, cy = (intrinsics[:, i].to(depth.dtype).view(n, 1, 1) for i in range(4))
    return torch.stack([(u - cx) * depth / fx, (v - cy) * depth / fy, depth], dim=1)


def normals(depth: torch.Tensor, intrinsics: torch.Tensor) -> torch.Tensor:
    """Unnormalised normals (N,3,H,W): cross(P(u+1,v) - P(u,v), P(u,v+1) - P(u,v)); the last row
    and column (no forward neighbour) are 0."""
    p = back_project(depth, intrinsics)
    du = torch.zeros_like(p)
    dv = torch.zeros_like(p)
    du[:, :, :, :-1] = p[:, :, :, 1:] - p[:, :, :, :-1]
    dv[:, :, :-1, :] = p[:, :, 1:, :] - p[:, :, :-1, :]
    return torch.cross(du, dv, dim=1)


def normal_loss(pred: torch.Tensor, gt: torch.Tensor, m: torch.Tensor, intrinsics: torch.Tensor,
                eps: float = 1e-12) -> torch.Tensor:
    """mean over M' of 1 - cos(n(pred), n(gt)); 0 when M' is empty."""
    mp = shrink_cross(m)
    count = mp.sum()
    if count == 0:
        return pred.sum() * 0.0
    cos = F.cosine_similarity(normals(pred, intrinsics), normals(gt, intrinsics), dim=1, eps=eps)
    return (1.0 - cos)[mp].sum() / count


def masked_mse(pred: torch.Tensor, gt: torch.Tensor, m: torch.Tensor) -> torch.Tensor:
    count = m.sum()
    if count == 0:
        return pred.sum() * 0.0
    return ((pred - gt) ** 2)[m].sum() / count


def training_loss(pred: torch.Tensor, gt: torch.Tensor, mask: torch.Tensor, intrinsics: torch.Tensor,
                  normal_weight: float, whole_image_weight: float = 0.0) -> Dict[str, torch.Tensor]:
    """{'loss', 'mse', 'normal'[, 'mse_all']}. whole_image_weight > 0 adds an MSE over every pixel
    with GT (an extension, off by default: the paper's loss covers the objects only)."""
    m = loss_mask(gt, mask)
    mse = masked_mse(pred, gt, m)
    nl = normal_loss(pred, gt, m, intrinsics)
    total = mse + normal_weight * nl
    out = {"mse": mse, "normal": nl}
    if whole_image_weight > 0:
        mse_all = masked_mse(pred, gt, gt >= GT_MIN)
        total = total + whole_image_weight * mse_all
        out["mse_all"] = mse_all
    out["loss"] = total
    return out
