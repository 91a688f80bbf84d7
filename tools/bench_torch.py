#!/usr/bin/env python3
"""Time the PyTorch reference on given weights: the baseline for the C++ runner's speed.

  /usr/bin/python3 tools/bench_torch.py --weights FILE.h5|FILE.pth [--arch tdcnet|hdcnet|dfnet]
      [--height 240 --width 320] [--threads 2] [--repeat 10] [--warmup 2] [--profile]
      [--compare HDC_EVAL_EXE [--rounds 3] [--precision fp32|bf16]
       [--onnx FILE.onnx [--ort-prefix NPM_PREFIX]]]

FILE.h5 is a weights format v1 file (built into the reference model through tools/hdc_models,
as the C++ runner reads it); FILE.pth a PyTorch checkpoint (needs --arch, converted in memory as
convert_checkpoint.py would). The input is the synthetic RGB-D pattern `hdc-eval bench` uses.
Prints one JSON object: median_s, min_s (per frame, batch 1, eval mode, no grad), cpu_s, gflop
(PyTorch profiler FLOP count plus the transposed convolutions, which the profiler does not
count), gflop_profiler, gflops_per_s (gflop / median_s), peak_rss_mb (peak resident memory of
this process), and what was measured; --profile adds the time per operator (top 12).

--compare runs `HDC_EVAL_EXE bench` on the same weights, size and thread count in alternating
rounds with this process's timed runs (the machine's load then hits both sides alike) and prints
{"torch": {...}, "hdc": {...}, "ratio_median": hdc/torch, "ratio_min": ...}; --precision bf16
runs the hdc-eval side in bf16 (its "vs_fp32" error is in its JSON), PyTorch stays fp32.
--onnx adds ONNX Runtime (tools/bench_onnxruntime.mjs on the export of the same weights, made by
tools/export_onnx.py) to every round: the output then also has "ort", "ratio_vs_ort_median",
"ratio_vs_ort_min" (hdc / ort) and "ratio_ort_vs_torch_median". Every comparison prints "cpu": the
CPU model and the flags that decide the kernels (avx2, avx512f, avx512_bf16, amx_*).
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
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


def bench_input(h: int, w: int):
    """rgb = 0.5 + 0.5 sin(0.05 x + 0.07 y + c); depth = 0.5 + 0.3 y/H + 0.1 cos(0.03 x) with a
    zero hole over [H/3, H/2) x [W/3, W/2): the same arrays as `hdc-eval bench`."""
    y, x = np.meshgrid(np.arange(h, dtype=np.float64), np.arange(w, dtype=np.float64), indexing="ij")
    rgb = np.stack([0.5 + 0.5 * np.sin(0.05 * x + 0.07 * y + c) for c in range(3)])[None]
    depth = 0.5 + 0.3 * y / h + 0.1 * np.cos(0.03 * x)
    depth[h // 3:h // 2, w // 3:w // 2] = 0.0
    return (torch.from_numpy(rgb.astype(np.float32)),
            torch.from_numpy(depth.astype(np.float32)[None]))


def cpu_info() -> dict:
    """lscpu's model name and the flags that decide which kernels run."""
    info = {"model": "unknown", "flags": []}
    try:
        text = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return info
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "Model name":
            info["model"] = value.strip()
        elif key.strip() == "Flags":
            have = value.split()
            info["flags"] = [f for f in have if f in ("avx2", "fma", "avx512f", "avx512_bf16", "avx512_vnni")
                             or f.startswith("amx")]
    info["cores"] = os.cpu_count()
    return info


def ort_run(args, iters: int) -> dict:
    node = [os.environ.get("NODE", "node"), os.path.join(os.path.dirname(os.path.abspath(__file__)),
            "bench_onnxruntime.mjs"), "--model", args.onnx, "--threads", str(args.threads), "--iters", str(iters),
            "--warmup", str(args.warmup)]
    if args.ort_prefix:
        node += ["--prefix", args.ort_prefix]
    run = subprocess.run(node, capture_output=True, text=True)
    if run.returncode != 0:
        raise SystemExit(f"bench_torch: error: ONNX Runtime bench failed: {run.stderr.strip()}")
    return json.loads(run.stdout)


def merged_runs(runs: list) -> dict:
    """One JSON for several rounds of an external bench: medians and minima over every pass."""
    times = [t for r in runs for t in r["times_s"]]
    out = dict(runs[-1])
    out.update({"median_s": statistics.median(times), "min_s": min(times),
                "cpu_s": statistics.median([r["cpu_s"] for r in runs]),
                "peak_rss_mb": max(r["peak_rss_mb"] for r in runs), "iters": len(times)})
    del out["times_s"]
    return out


def cpu_seconds() -> float:
    u = resource.getrusage(resource.RUSAGE_SELF)
    return u.ru_utime + u.ru_stime


def timed_runs(model, rgb, depth, n: int):
    wall, cpu = [], []
    with torch.no_grad():
        for _ in range(max(1, n)):
            c0 = cpu_seconds()
            t0 = time.perf_counter()
            model(rgb, depth)
            wall.append(time.perf_counter() - t0)
            cpu.append(cpu_seconds() - c0)
    return wall, cpu


def operator_profile(model, rgb, depth, top: int = 12) -> dict:
    from torch.profiler import ProfilerActivity, profile

    with torch.no_grad(), profile(activities=[ProfilerActivity.CPU]) as prof:
        model(rgb, depth)
    rows = sorted(prof.key_averages(), key=lambda e: e.self_cpu_time_total, reverse=True)[:top]
    return {e.key: {"self_s": e.self_cpu_time_total / 1e6, "calls": e.count} for e in rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    ap.add_argument("--weights", required=True)
    ap.add_argument("--arch", default=None, help="for .pth checkpoints")
    ap.add_argument("--height", type=int, default=240)
    ap.add_argument("--width", type=int, default=320)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--repeat", type=int, default=10)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--profile", action="store_true", help="time per operator (one extra run)")
    ap.add_argument("--compare", metavar="HDC_EVAL_EXE", default=None,
                    help="alternate with `HDC_EVAL_EXE bench` on the same weights and input")
    ap.add_argument("--rounds", type=int, default=3, help="alternating rounds for --compare")
    ap.add_argument("--precision", choices=["fp32", "bf16"], default="fp32",
                    help="precision of the hdc-eval side of --compare (PyTorch stays fp32)")
    ap.add_argument("--onnx", default=None, help="with --compare: also ONNX Runtime on this export")
    ap.add_argument("--ort-prefix", default=os.environ.get("HDC_ORT_PREFIX"),
                    help="npm prefix holding onnxruntime-node (default $HDC_ORT_PREFIX)")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    model, arch = load(args)
    model.eval()
    rgb, depth = bench_input(args.height, args.width)
    with torch.no_grad():
        for _ in range(args.warmup):
            model(rgb, depth)
    if args.onnx and not args.compare:
        raise SystemExit("bench_torch: error: --onnx needs --compare HDC_EVAL_EXE")
    times, cpus, hdc_runs, ort_runs = [], [], [], []
    for _ in range(max(1, args.rounds if args.compare else 1)):
        wall, cpu = timed_runs(model, rgb, depth, args.repeat)
        times += wall
        cpus += cpu
        if args.compare:
            cmd = [args.compare, "bench", "--weights", args.weights, "--width", str(args.width),
                   "--height", str(args.height), "--threads", str(args.threads), "--iters",
                   str(args.repeat), "--warmup", str(args.warmup), "--format", "json",
                   "--precision", args.precision]
            out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
            hdc_runs.append(json.loads(out))
            if args.onnx:
                ort_runs.append(ort_run(args, args.repeat))
    flop_prof = profiler_flop(model, rgb, depth)
    flop = flop_prof + conv_transpose_flop(model, rgb, depth)
    median = statistics.median(times)
    result = {
        "median_s": median,
        "min_s": min(times),
        "cpu_s": statistics.median(cpus),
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
    if args.profile:
        result["profile"] = operator_profile(model, rgb, depth)
    if not args.compare:
        print(json.dumps(result))
        return 0
    hdc = merged_runs(hdc_runs)
    hdc["gflops_per_s"] = hdc["gflop"] / hdc["median_s"]
    report = {"cpu": cpu_info(), "torch": result, "hdc": hdc,
              "ratio_median": hdc["median_s"] / result["median_s"],
              "ratio_min": hdc["min_s"] / result["min_s"],
              "ratio_cpu": hdc["cpu_s"] / result["cpu_s"]}
    if ort_runs:
        ort = merged_runs(ort_runs)
        ort["own_peak_rss_mb"] = ort["peak_rss_mb"] - ort["node_baseline_rss_mb"]
        report.update({"ort": ort, "ratio_vs_ort_median": hdc["median_s"] / ort["median_s"],
                       "ratio_vs_ort_min": hdc["min_s"] / ort["min_s"],
                       "ratio_ort_vs_torch_median": ort["median_s"] / result["median_s"]})
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
