#!/usr/bin/env python3
"""Golden files for the C++ model runner: random-weight HDCNet variants with the reference output.

  python3 tools/make_model_goldens.py [--out tests/model/golden]     reduced width (committed)
  python3 tools/make_model_goldens.py --full-width --out DIR          paper config (test time only)

For each SMFM/BTMFM variant (arch "tdcnet" when both are off) one seeded set of random weights
(BatchNorm statistics and affine parameters, LayerNorms, position bias tables and the Mamba
parameters randomised too) is written twice, with a 240x320 and a 250x333 input, as weights
format v1 files with a /golden group (rgb (1,3,H,W), depth (1,H,W) with a hole and zero pixels,
pred (1,H,W)); likewise DFNet as dfnet-240x320.h5 and dfnet-250x333.h5. Weights and inputs are rounded to short mantissas so the gzip-compressed reduced
files stay small; the output is the float32 reference computation on exactly those values.
Deterministic: the same command on the same machine writes byte-identical files.
"""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn as nn  # noqa: E402

from hdc_models.config import DFNetConfig, HDCNetConfig  # noqa: E402
from hdc_models.dfnet import DFNet  # noqa: E402
from hdc_models.fusion import Mamba  # noqa: E402
from hdc_models.hdcnet import HDCNet  # noqa: E402
from hdc_models.swin import WindowAttention  # noqa: E402
from hdc_models.weights_io import write_weights  # noqa: E402

SIZES = [(240, 320), (250, 333)]
VARIANTS = [(False, False), (True, False), (False, True), (True, True)]
UNUSED_PREFIXES = ("resnet.fc.", "encoder.head.", "encoder.norm.")


def reduced_config(smfm: bool, btmfm: bool) -> HDCNetConfig:
    return HDCNetConfig(smfm=smfm, btmfm=btmfm, embed_dim=8, depths=[2, 2, 2, 2], num_heads=[2, 2, 4, 4],
                        resnet_widths=[8, 16, 32, 64], resnet_blocks=[2, 1, 1, 1], decoder_width=16, head_width=8,
                        mamba_dt_rank=HDCNetConfig.default_dt_rank(64))


def short_mantissa(t: torch.Tensor) -> torch.Tensor:
    return t.to(torch.bfloat16).to(torch.float32)


@torch.no_grad()
def randomise(model: nn.Module, gen: torch.Generator, upstream_last_conv: bool = True, gain: float = 2.0) -> None:
    """Default init plus randomised statistics/affine parameters, so every parameter matters."""

    def randn(*shape):
        return torch.randn(*shape, generator=gen)

    def rand(*shape):
        return torch.rand(*shape, generator=gen)

    for name, m in model.named_modules():
        if isinstance(m, (nn.Conv1d, nn.Conv2d, nn.ConvTranspose2d, nn.Linear)):
            fan_in = m.weight[0].numel() if not isinstance(m, nn.ConvTranspose2d) else m.weight.shape[0] * 4
            m.weight.copy_(randn(*m.weight.shape) * math.sqrt(gain / fan_in))
            if m.bias is not None:
                m.bias.copy_(randn(*m.bias.shape) * 0.1)
        elif isinstance(m, nn.MultiheadAttention):
            m.in_proj_weight.copy_(randn(*m.in_proj_weight.shape) * math.sqrt(1.0 / m.embed_dim))
            m.in_proj_bias.copy_(randn(*m.in_proj_bias.shape) * 0.1)
        elif isinstance(m, nn.BatchNorm2d):
            c = m.num_features
            m.weight.copy_(1 + 0.2 * randn(c))
            m.bias.copy_(0.1 * randn(c))
            m.running_mean.copy_(0.1 * randn(c))
            m.running_var.copy_(0.5 + rand(c))
        elif isinstance(m, nn.LayerNorm):
            m.weight.copy_(1 + 0.2 * randn(*m.weight.shape))
            m.bias.copy_(0.1 * randn(*m.bias.shape))
        if isinstance(m, WindowAttention):
            m.relative_position_bias_table.copy_(0.5 * randn(*m.relative_position_bias_table.shape))
        if isinstance(m, Mamba):
            m.A_log.add_(0.2 * randn(*m.A_log.shape))
            m.D.copy_(1 + 0.2 * randn(*m.D.shape))
            dt = torch.exp(rand(m.inner) * (math.log(0.5) - math.log(0.01)) + math.log(0.01))
            m.dt_proj.bias.copy_(dt + torch.log(-torch.expm1(-dt)))  # inverse softplus
    # The last conv: upstream's init scale (std sqrt(2 / (k*k*out))) so the output varies over the
    # image (its bias is set by centre_output_bias).
    if upstream_last_conv:
        model.final[3].weight.copy_(randn(*model.final[3].weight.shape) * math.sqrt(2.0 / 9))
    for key, value in model.state_dict().items():
        if key.startswith(UNUSED_PREFIXES) and value.is_floating_point():
            value.zero_()  # unused by the forward pass; zeros keep the files small
        elif value.is_floating_point():
            value.copy_(short_mantissa(value))


@torch.no_grad()
def centre_output_bias(model: HDCNet, rgb: np.ndarray, depth: np.ndarray) -> None:
    """Bias of the last conv such that about 85% of the output is above the final ReLU (a golden
    that is mostly clipped to zero would test little)."""
    last = model.final[3]
    seen = []
    handle = last.register_forward_hook(lambda m, i, o: seen.append(o - m.bias.view(1, -1, 1, 1)))
    model(torch.from_numpy(rgb), torch.from_numpy(depth))
    handle.remove()
    q = torch.quantile(seen[0].flatten()[::7], 0.15)
    last.bias.fill_(float(short_mantissa(torch.tensor(0.05 - float(q)))))


def make_inputs(h: int, w: int, seed: int):
    g = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    rgb = np.stack([0.5 + 0.4 * np.sin(xx / (9 + 4 * c) + yy / (13 + 3 * c) + c) for c in range(3)])
    rgb = rgb + 0.03 * g.standard_normal(rgb.shape)
    rgb = np.clip(np.round(rgb * 255), 0, 255) / 256.0
    depth = 0.6 + 0.5 * yy / h + 0.1 * np.cos(xx / 17.0)
    cy, cx, r = h * 0.55, w * 0.45, min(h, w) * 0.2
    depth = np.where((yy - cy) ** 2 + (xx - cx) ** 2 < r * r, depth - 0.15, depth)  # an "object"
    depth = depth + 0.003 * g.standard_normal(depth.shape)
    depth = np.round(depth * 1024) / 1024.0
    depth[int(h * 0.2):int(h * 0.4), int(w * 0.6):int(w * 0.85)] = 0.0  # a rectangular hole
    depth[g.random(depth.shape) < 0.05] = 0.0  # scattered invalid pixels
    return rgb[None].astype(np.float32), depth[None].astype(np.float32)


def variant_name(smfm: bool, btmfm: bool, h: int, w: int) -> str:
    return f"hdcnet-smfm{int(smfm)}-btmfm{int(btmfm)}-{h}x{w}.h5"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    here = os.path.dirname(os.path.abspath(__file__))
    ap.add_argument("--out", default=os.path.join(here, "..", "tests", "model", "golden"))
    ap.add_argument("--full-width", action="store_true", help="the paper's config instead of the reduced one")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    for smfm, btmfm in VARIANTS:
        seed = 1000 + 2 * int(smfm) + int(btmfm) + (100 if args.full_width else 0)
        cfg = HDCNetConfig(smfm=smfm, btmfm=btmfm) if args.full_width else reduced_config(smfm, btmfm)
        width = "full-width (paper config)" if args.full_width else "reduced-width"
        cfg.provenance = (f"tools/make_model_goldens.py: random {width} weights, torch seed {seed}, "
                          "PyTorch reference output (not a trained model)")
        torch.manual_seed(seed)
        model = HDCNet(cfg).eval()
        randomise(model, torch.Generator().manual_seed(seed))
        centre_output_bias(model, *make_inputs(*SIZES[0], seed))
        arch = "hdcnet" if (smfm or btmfm) else "tdcnet"
        for h, w in SIZES:
            write_golden(model, arch, os.path.join(args.out, variant_name(smfm, btmfm, h, w)), seed, h, w,
                         not args.full_width)
    # DFNet (TransCG baseline), one weight set at both sizes; no final ReLU, so no bias centring.
    seed = 2000 + (100 if args.full_width else 0)
    cfg = DFNetConfig() if args.full_width else DFNetConfig(hidden=16, L=3, k=6)
    cfg.provenance = (f"tools/make_model_goldens.py: random {'full-width' if args.full_width else 'reduced-width'} "
                      f"DFNet weights, torch seed {seed}, PyTorch reference output (not a trained model)")
    torch.manual_seed(seed)
    model = DFNet(cfg).eval()
    randomise(model, torch.Generator().manual_seed(seed), upstream_last_conv=False, gain=1.0)
    for h, w in SIZES:
        write_golden(model, "dfnet", os.path.join(args.out, f"dfnet-{h}x{w}.h5"), seed, h, w, not args.full_width)
    return 0


def write_golden(model, arch, path, seed, h, w, compress):
    rgb, depth = make_inputs(h, w, seed * 7 + h + w)
    with torch.no_grad():
        pred = model(torch.from_numpy(rgb), torch.from_numpy(depth)).numpy()
    if not np.isfinite(pred).all():
        raise RuntimeError(f"non-finite reference output for {path}")
    write_weights(path, arch, model.config_with_eps().to_dict(), model.state_dict(),
                  golden={"rgb": rgb, "depth": depth, "pred": pred}, compress=compress)
    print(f"wrote {os.path.normpath(path)} ({os.path.getsize(path) / 1e6:.2f} MB, "
          f"pred {pred.min():.4f}..{pred.max():.4f}, {100 * (pred > 0).mean():.0f}% > 0)")


if __name__ == "__main__":
    sys.exit(main())
