"""TDCNet decoder (`decoder.`): MFFM fusion of neighbouring scales, then four UpSampleBN steps.

Odd sizes (not handled upstream; upstream only runs sizes divisible by 32): the 2x2 average pool
in MFFMfusion averages the valid elements of each window (ceil mode), and each transposed-conv
output is cropped at the right/bottom to the size of what it is joined with next (the skip
feature for up1-up3, the network input for up4). For even sizes both are exactly upstream.
"""
from __future__ import annotations

from typing import List

import torch
import torch.nn as nn
import torch.nn.functional as F


class SpatialAttention(nn.Module):
    def __init__(self):
        super().__init__()
        self.sa = nn.Conv2d(2, 1, 7, padding=3, padding_mode="reflect", bias=True)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.sa(torch.cat([x.mean(dim=1, keepdim=True), x.amax(dim=1, keepdim=True)], dim=1))


class ChannelAttention(nn.Module):
    def __init__(self, dim: int, reduction: int = 8):
        super().__init__()
        self.ca = nn.Sequential(nn.Conv2d(dim, dim // reduction, 1), nn.ReLU(inplace=True),
                                nn.Conv2d(dim // reduction, dim, 1))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.ca(x.mean(dim=(2, 3), keepdim=True))


class PixelAttention(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.pa2 = nn.Conv2d(2 * dim, dim, 7, padding=3, padding_mode="reflect", groups=dim, bias=True)

    def forward(self, x: torch.Tensor, a: torch.Tensor) -> torch.Tensor:
        b, c, h, w = x.shape
        inter = torch.stack([x, a], dim=2).reshape(b, 2 * c, h, w)  # s_0, a_0, s_1, a_1, ...
        return torch.sigmoid(self.pa2(inter))


class MFFM(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.sa = SpatialAttention()
        self.ca = ChannelAttention(dim, 8)
        self.pa = PixelAttention(dim)
        self.conv = nn.Conv2d(dim, dim, 1, bias=True)

    def forward(self, x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        s = x + y
        a = self.sa(s) + self.ca(s)
        w = torch.sigmoid(self.pa(s, a))  # the second sigmoid is upstream's, its weights expect it
        return self.conv(s + w * x + (1 - w) * y)


class MFFMfusion(nn.Module):
    def __init__(self, dim: int):
        super().__init__()
        self.fusionmoudle = MFFM(dim)  # upstream spelling

    def forward(self, cur: torch.Tensor, prev: torch.Tensor) -> torch.Tensor:
        p = F.avg_pool2d(prev.repeat(1, 2, 1, 1), 2, ceil_mode=True)
        return self.fusionmoudle(p, cur)


class UpSampleBN(nn.Module):
    def __init__(self, cin: int, cout: int):
        super().__init__()
        self._net = nn.Sequential(
            nn.Conv2d(cin, cin, 3, 1, 1), nn.BatchNorm2d(cin), nn.LeakyReLU(0.01),
            nn.Conv2d(cin, cin, 3, 1, 1), nn.BatchNorm2d(cin), nn.LeakyReLU(0.01))
        # upstream passes the channel count as BatchNorm2d's eps
        self.up_net = nn.Sequential(nn.ConvTranspose2d(cin, cout, 2, 2), nn.BatchNorm2d(cout, eps=float(cout)),
                                    nn.ReLU(True))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.up_net(self._net(x) + x)


def crop_to(x: torch.Tensor, h: int, w: int) -> torch.Tensor:
    return x[:, :, :h, :w]


class TDCDecoder(nn.Module):
    def __init__(self, dims: List[int], width: int, head_width: int):
        super().__init__()
        self.MFFM1 = MFFMfusion(dims[1])
        self.MFFM2 = MFFMfusion(dims[2])
        self.MFFM3 = MFFMfusion(dims[3])
        self.up1 = UpSampleBN(dims[3], width)
        self.up2 = UpSampleBN(width + dims[2], width)
        self.up3 = UpSampleBN(width + dims[1], width)
        self.up4 = UpSampleBN(width + dims[0], head_width)

    def forward(self, f: List[torch.Tensor], out_h: int, out_w: int) -> torch.Tensor:
        f1 = f[0]
        f2 = self.MFFM1(f[1], f1)
        f3 = self.MFFM2(f[2], f2)
        f4 = self.MFFM3(f[3], f3)
        d = crop_to(self.up1(f4), *f3.shape[-2:])
        d = crop_to(self.up2(torch.cat([d, f3], 1)), *f2.shape[-2:])
        d = crop_to(self.up3(torch.cat([d, f2], 1)), *f1.shape[-2:])
        return crop_to(self.up4(torch.cat([d, f1], 1)), out_h, out_w)
