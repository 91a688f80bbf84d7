#!/usr/bin/python3
"""Throughput of the evaluation the way the peer repositories do it, for comparison with
hdc-eval's C++ path (see tests/metrics/bench_metrics.cpp and `hdc-eval --dataset ...`).

One frame at a time, single process, as TransCG's loader + metrics do (minus torch): for every
sample of a TransCG-layout dataset (e.g. `hdc-eval synth --layout transcg` output):
cv2.imread the RGB, raw depth, GT depth and mask PNGs; cv2.resize to 320x240 with
INTER_NEAREST; depth to metres (D435 / 1000, L515 / 4000); NaN -> 0; outside [min, max] -> 0;
then numpy metrics of the `transcg` protocol (M = mask AND GT >= 0.01: RMSE, REL, MAE,
delta 1.05/1.10/1.25) with the raw depth as the prediction. Prints frames/s (wall and per
CPU-second, since a shared machine's wall clock is noisy) and the split of the CPU time per
frame between decoding each file (RGB, raw depth, GT depth, mask) and resize+metrics.
With --json the same figures are printed as one JSON object instead (bench_metrics reads it).

Usage: /usr/bin/python3 tools/bench_metrics_python.py ROOT [--split all|train|test]
       [--min-depth 0.3] [--max-depth 1.5] [--repeat N] [--json]
"""
import argparse
import json
import os
import time

import cv2
import numpy as np


def samples(root, split):
    with open(os.path.join(root, "metadata.json")) as f:
        meta = json.load(f)
    scenes = meta["train"] + meta["test"] if split == "all" else meta[split]
    out = []
    for s in sorted(scenes):
        with open(os.path.join(root, f"scene{s}", "metadata.json")) as f:
            sm = json.load(f)
        for cam, key in ((1, "D435_valid_perspective_list"), (2, "L515_valid_perspective_list")):
            for p in sm[key]:
                out.append((os.path.join(root, f"scene{s}", str(p)), cam))
    return out


PARTS = ("rgb", "raw_depth", "gt_depth", "mask")


def decode(path, cam, part_cpu, skip_rgb=False):
    """Reads the four images as the peer loaders do (the RGB image not with skip_rgb, for a
    scoring-only comparison); adds each one's CPU time to part_cpu."""
    t0 = time.process_time()
    rgb = None if skip_rgb else cv2.cvtColor(cv2.imread(os.path.join(path, f"rgb{cam}.png")), cv2.COLOR_BGR2RGB)
    t1 = time.process_time()
    depth = cv2.imread(os.path.join(path, f"depth{cam}.png"), cv2.IMREAD_UNCHANGED)
    t2 = time.process_time()
    gt = cv2.imread(os.path.join(path, f"depth{cam}-gt.png"), cv2.IMREAD_UNCHANGED)
    t3 = time.process_time()
    mask = cv2.imread(os.path.join(path, f"depth{cam}-gt-mask.png"), cv2.IMREAD_UNCHANGED)
    t4 = time.process_time()
    for name, dt in zip(PARTS, (t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
        if name in part_cpu:
            part_cpu[name] += dt
    return rgb, depth, gt, mask


def prepare(rgb, depth, gt, mask, cam, min_depth, max_depth):
    scale = 1000.0 if cam == 1 else 4000.0
    if rgb is not None:
        rgb = cv2.resize(rgb, (320, 240), interpolation=cv2.INTER_NEAREST)
    depth = cv2.resize(depth, (320, 240), interpolation=cv2.INTER_NEAREST).astype(np.float32)
    gt = cv2.resize(gt, (320, 240), interpolation=cv2.INTER_NEAREST).astype(np.float32)
    mask = cv2.resize(mask, (320, 240), interpolation=cv2.INTER_NEAREST)
    depth /= scale
    gt /= scale
    for d in (depth, gt):
        d[np.isnan(d)] = 0
        d[(d < min_depth) | (d > max_depth)] = 0
    return rgb, depth, gt, (mask > 0)


def metrics(pred, gt, mask):
    m = mask & (gt >= 0.01)
    n = m.sum()
    if n == 0:
        return None
    d = pred[m].astype(np.float64)
    g = gt[m].astype(np.float64)
    e = np.abs(d - g)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.maximum(d / g, g / d)
    ratio[~np.isfinite(ratio)] = np.inf
    return {"rmse": float(np.sqrt((e * e).mean())), "rel": float((e / g).mean()),
            "mae": float(e.mean()),
            **{f"d{int(t * 100)}": float(100.0 * (ratio < t).mean()) for t in (1.05, 1.10, 1.25)}}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("root")
    ap.add_argument("--split", default="all")
    ap.add_argument("--min-depth", type=float, default=0.3)
    ap.add_argument("--max-depth", type=float, default=1.5)
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--skip-rgb", action="store_true",
                    help="do not read the RGB image (scoring needs only depth, GT and mask)")
    ap.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    a = ap.parse_args()
    cv2.setNumThreads(1)  # one core, like a per-core comparison
    items = samples(a.root, a.split)
    start = time.perf_counter()
    cpu_start = time.process_time()
    frames, total_mae = 0, 0.0
    part_cpu = {name: 0.0 for name in PARTS if not (a.skip_rgb and name == "rgb")}
    for _ in range(a.repeat):
        for path, cam in items:
            parts = decode(path, cam, part_cpu, a.skip_rgb)
            _, depth, gt, mask = prepare(*parts, cam, a.min_depth, a.max_depth)
            r = metrics(depth, gt, mask)
            frames += 1
            if r:
                total_mae += r["mae"]
    elapsed = time.perf_counter() - start
    cpu = time.process_time() - cpu_start
    decode_cpu = sum(part_cpu.values())
    if a.json:
        print(json.dumps({
            "frames": frames, "wall_s": elapsed, "cpu_s": cpu,
            "frames_per_second": frames / elapsed, "frames_per_cpu_second": frames / cpu,
            "ms_per_frame": {**{n: 1000 * t / frames for n, t in part_cpu.items()},
                             "resize_metrics": 1000 * (cpu - decode_cpu) / frames},
            "mean_raw_mae": total_mae / max(1, frames)}))
        return
    split = ", ".join(f"{n} {1000 * t / frames:.2f}" for n, t in part_cpu.items())
    print(f"python: {frames} frames in {elapsed:.3f} s wall = {frames / elapsed:.2f} frames/s; "
          f"{cpu:.3f} s CPU = {frames / cpu:.2f} frames per CPU-second "
          f"(decode {1000 * decode_cpu / frames:.2f} ms/frame [{split}], resize+metrics "
          f"{1000 * (cpu - decode_cpu) / frames:.2f} ms/frame; mean raw MAE "
          f"{total_mae / max(1, frames):.6f})")

if __name__ == "__main__":
    main()
