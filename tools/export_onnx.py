#!/usr/bin/env python3
"""Export a weights file's reference model to ONNX: the peer runtime's copy of the same network.

  /usr/bin/python3 tools/export_onnx.py --weights FILE.h5 --out FILE.onnx [--height 240 --width 320]
      [--opset 13] [--save-io DIR]

FILE.h5 is a weights format v1 file (TDCNet, HDCNet or DFNet), built into the PyTorch reference
module (tools/hdc_models) exactly as the C++ runner reads it. The graph is traced at one input
size (inputs `rgb` (1,3,H,W) in [0,1] and `depth` (1,H,W) metres, output `pred` (1,H,W)); ONNX
Runtime then runs that size. The export is checked on the bench input (the synthetic RGB-D
pattern of `hdc-eval bench`): with ONNX Runtime (tools/bench_onnxruntime.mjs under --ort-prefix,
default $HDC_ORT_PREFIX) against the PyTorch reference module, printed as `max_abs_ort_vs_torch`
(metres). --save-io DIR keeps
rgb.npy, depth.npy and pred.npy (the reference output) of that input.

Rewrites needed for torch 1.13's exporter, each exact for the sizes it applies to:
- HDCNet's decoder pools with avg_pool2d(2, ceil_mode=True); on even maps that is a plain 2x2/2
  average pool, which is what is exported (odd maps are refused: ceil-mode windows that hang over
  the edge average only their valid elements, which ONNX's AveragePool does not promise).
- The Swin shift mask, a function of the map size only, enters the graph as a constant.
- BTMFM's Mamba scan is a Python loop over the stage-4 tokens; tracing unrolls it (80 steps at
  240x320), so HDCNet exports as plain ONNX ops.
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import warnings

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn.functional as F  # noqa: E402

from bench_torch import bench_input  # noqa: E402
from hdc_models.weights_io import load_model  # noqa: E402


class _ConstantShiftMask:
    """The Swin shift mask depends on the map size only; built eagerly (numpy) it enters the trace
    as a constant instead of as comparison ops (which torch 1.13 exports with mixed types)."""

    def __enter__(self):
        from hdc_models import swin

        self.swin, self.orig = swin, swin.shift_mask
        swin.shift_mask = lambda hp, wp, ws, shift: torch.from_numpy(self.orig(hp, wp, ws, shift).numpy().copy())
        return self

    def __exit__(self, *exc):
        self.swin.shift_mask = self.orig
        return False


class _EvenAvgPool:
    """Swaps F.avg_pool2d(x, 2, ceil_mode=True) for the identical-on-even-maps 2x2/2 pool while
    the graph is traced."""

    def __enter__(self):
        self.orig = F.avg_pool2d

        def pool(x, kernel_size, stride=None, padding=0, ceil_mode=False, *args, **kwargs):
            if ceil_mode and kernel_size == 2 and (stride in (None, 2)) and padding == 0:
                if x.shape[-1] % 2 or x.shape[-2] % 2:
                    raise SystemExit(f"export_onnx: error: a ceil-mode 2x2 pool meets a {x.shape[-2]}x{x.shape[-1]} map; "
                                     "export at a size whose decoder maps are even (e.g. a multiple of 32)")
                return self.orig(x, 2, 2)
            return self.orig(x, kernel_size, stride, padding, ceil_mode, *args, **kwargs)

        F.avg_pool2d = pool
        return self

    def __exit__(self, *exc):
        F.avg_pool2d = self.orig
        return False


def export(weights: str, out: str, height: int, width: int, opset: int, save_io: str | None,
           ort_prefix: str | None) -> dict:
    model, wf = load_model(weights)
    rgb, depth = bench_input(height, width)
    with torch.no_grad():
        ref = model(rgb, depth)
    # Traced with autograd on: under no_grad nn.MultiheadAttention (BTMFM) takes its fused fast
    # path, an operator ONNX does not have.
    with _EvenAvgPool(), _ConstantShiftMask(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        traced = torch.jit.trace(model, (rgb, depth), check_trace=False)
        tmp = out + ".tmp"
        torch.onnx.export(traced, (rgb, depth), tmp, input_names=["rgb", "depth"], output_names=["pred"],
                          opset_version=opset, do_constant_folding=True)
    os.replace(tmp, out)
    result = {"arch": wf.arch, "onnx": out, "height": height, "width": width, "opset": opset,
              "onnx_mb": os.path.getsize(out) / 2**20}
    if save_io:
        os.makedirs(save_io, exist_ok=True)
        np.save(os.path.join(save_io, "rgb.npy"), rgb.numpy())
        np.save(os.path.join(save_io, "depth.npy"), depth.numpy())
        np.save(os.path.join(save_io, "pred.npy"), ref.numpy())
    if ort_prefix:
        io_dir = save_io or tempfile.mkdtemp(prefix="export_onnx-")
        np.save(os.path.join(io_dir, "pred.npy"), ref.numpy())
        node = [shutil.which("node") or "node", os.path.join(HERE, "bench_onnxruntime.mjs"), "--model", out,
                "--prefix", ort_prefix, "--warmup", "0", "--iters", "1", "--threads", str(torch.get_num_threads()),
                "--ref", os.path.join(io_dir, "pred.npy")]
        run = subprocess.run(node, capture_output=True, text=True)
        if run.returncode != 0:
            raise SystemExit(f"export_onnx: error: ONNX Runtime could not run '{out}': {run.stderr.strip()}")
        result["max_abs_ort_vs_torch"] = json.loads(run.stdout)["max_abs_vs_ref"]
    else:
        result["max_abs_ort_vs_torch"] = None
        result["note"] = "no --ort-prefix / HDC_ORT_PREFIX: not checked under ONNX Runtime"
    try:
        import onnx  # not a dependency; Debian 12 has python3-onnx only in later releases

        onnx.checker.check_model(out)
        result["onnx_checker"] = "ok"
    except ImportError:
        result["onnx_checker"] = "onnx not installed"
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--weights", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--opset", type=int, default=13)
    ap.add_argument("--save-io", default=None, help="folder for rgb.npy, depth.npy, pred.npy (the reference output)")
    ap.add_argument("--ort-prefix", default=os.environ.get("HDC_ORT_PREFIX"),
                    help="npm prefix holding onnxruntime-node (default $HDC_ORT_PREFIX)")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args(argv)
    torch.set_num_threads(max(1, args.threads))
    if not os.path.isfile(args.weights):
        raise SystemExit(f"export_onnx: error: weights file '{args.weights}' not found")
    print(json.dumps(export(args.weights, args.out, args.height, args.width, args.opset, args.save_io,
                            args.ort_prefix)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
