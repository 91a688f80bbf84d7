#!/usr/bin/env python3
"""Time the PyTorch reference on given weights: the baseline for the C++ runner's speed.

  python3 tools/bench_torch.py --weights FILE.h5|FILE.pth [--arch tdcnet|hdcnet|dfnet]
      [--height 240 --width 320] [--threads 2] [--repeat 10] [--warmup 2]

FILE.h5 is a weights format v1 file; FILE.pth a PyTorch checkpoint (needs --arch, converted in
memory as convert_checkpoint.py would). Prints one JSON object: median_s, min_s (per frame,
batch 1, eval mode, no grad), gflop (PyTorch profiler FLOP count plus the transposed convolutions,
which the profiler does not count), gflop_profiler, gflops_per_s (gflop / median_s),
peak_rss_mb (peak resident memory of this process), and what was measured.
"""
import argparse
import json
import os
import resource
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import torch  # noqa: E402
import torch.nn as nn  # noqa: E402


def load(args):
    if args.weights.endswith(".pth"):
        from hdc_models.checkpoint import model_from_state_dict, read_state_dict

        if not args.arch:
            raise SystemExit("bench_torch: error: --arch is required for a .pth checkpoint")
        sd = read_state_dict(args.weights)
        model, cfg = model_from_state_dict(args.arch, sd, args.weights)
        return model, args.arch
    from hdc_models.weights_io import load_model

    model, wf = load_model(args.weights)
    return model, wf.arch


def conv_transpose_flop(model: nn.Module, rgb, depth) -> float:
    total = [0.0]

    def hook(m, inp, out):
        x = inp[0]
        k = m.kernel_size[0] * m.kernel_size[1]
        total[0] += 2.0 * x.shape[0] * x.shape[2] * x.shape[3] * m.in_channels * m.out_channels * k / m.groups

    handles = [m.register_forward_hook(hook) for m in model.modules() if isinstance(m, nn.ConvTranspose2d)]
    with torch.no_grad():
        model(rgb, depth)
    for h in handles:
        h.remove()
    return total[0]


def profiler_flop(model: nn.Module, rgb, depth) -> float:
    from torch.profiler import ProfilerActivity, profile

    with torch.no_grad(), profile(activities=[ProfilerActivity.CPU], with_flops=True) as prof:
        model(rgb, depth)
    return float(sum(e.flops for e in prof.key_averages() if e.flops))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--weights", required=True)
    ap.add_argument("--arch", default=None, help="for .pth checkpoints")
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    model, arch = load(args)
    model.eval()
    g = np.random.default_rng(args.seed)
    rgb = torch.from_numpy(g.random((1, 3, args.height, args.width), dtype=np.float32))
    depth = torch.from_numpy((0.5 + g.random((1, args.height, args.width), dtype=np.float32)))
    with torch.no_grad():
        for _ in range(args.warmup):
            model(rgb, depth)
        times = []
        for _ in range(max(1, args.repeat)):
            t0 = time.perf_counter()
            model(rgb, depth)
            times.append(time.perf_counter() - t0)
    flop_prof = profiler_flop(model, rgb, depth)
    flop = flop_prof + conv_transpose_flop(model, rgb, depth)
    median = statistics.median(times)
    result = {
        "median_s": median,
        "min_s": min(times),
        "gflop": flop / 1e9,
        "gflop_profiler": flop_prof / 1e9,
        "gflops_per_s": flop / 1e9 / median,
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "weights": os.path.abspath(args.weights),
        "arch": arch,
        "height": args.height,
        "width": args.width,
        "threads": args.threads,
        "repeat": len(times),
        "torch": torch.__version__,
    }
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
