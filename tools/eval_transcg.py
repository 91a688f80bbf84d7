#!/usr/bin/env python3
"""Independent numpy check of the `transcg` protocol on a TransCG-layout root: raw sensor depth,
OpenCV inpainting and reference-model predictions (weights format v1 files).

  /usr/bin/python3 tools/eval_transcg.py --root DIR [--split all] [--weights NAME=FILE.h5 ...]
      [--depth-max 1.5] [--json OUT.json]

Protocol (datasets.md, `transcg`): RGB/raw/GT/mask resized to 320x240 with the floor nearest
rule; raw and GT outside [0.3, depth-max] m -> 0; M = mask AND GT >= 0.01 (whole image: GT >=
0.01); per-frame RMSE, REL, MAE, delta 1.05/1.10/1.25 (%), dataset value = mean over frames with
a non-empty M. Model input follows the model input conventions (RGB bilinear /255, the prepared
raw depth); the model output (320x240) is scored as is. Inpainting fills (raw == 0) OR mask on
the prepared raw depth, radius 5, with Telea (`inpaint-telea`) and Navier-Stokes (`inpaint-ns`,
what hdc-eval's `inpaint` method uses).
"""
import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from hdc_training.data import InputOptions, Sample, prepare, read_rgb, resize_nearest, transcg_samples  # noqa: E402,F401

import cv2  # noqa: E402

KEYS = ("rmse", "rel", "mae", "d105", "d110", "d125")


def frame_metrics(pred: np.ndarray, gt: np.ndarray, m: np.ndarray):
    if not m.any():
        return None
    d, t = pred[m].astype(np.float64), gt[m].astype(np.float64)
    err = d - t
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.maximum(d / t, np.where(d > 0, t / d, np.inf))
    return {"rmse": float(np.sqrt(np.mean(err ** 2))), "rel": float(np.mean(np.abs(err) / t)),
            "mae": float(np.mean(np.abs(err))), "d105": float(100 * np.mean(ratio < 1.05)),
            "d110": float(100 * np.mean(ratio < 1.10)), "d125": float(100 * np.mean(ratio < 1.25))}


def inpaint(depth: np.ndarray, mask: np.ndarray, flags: int) -> np.ndarray:
    holes = ((depth == 0) | (mask > 0)).astype(np.uint8) * 255
    if holes.all():
        return np.zeros_like(depth)
    return cv2.inpaint(depth.astype(np.float32), holes, 5, flags)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--root", required=True)
    ap.add_argument("--split", default="all")
    ap.add_argument("--weights", action="append", default=[], help="NAME=FILE.h5 (repeatable)")
    ap.add_argument("--depth-max", type=float, default=1.5)
    ap.add_argument("--json", default=None, help="also write the figures here")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    from hdc_models.weights_io import load_model

    models = {}
    for item in args.weights:
        name, _, path = item.partition("=")
        if not path:
            name, path = os.path.splitext(os.path.basename(item))[0], item
        models[name] = load_model(path)[0]
    opts = InputOptions(width=320, height=240, depth_min=0.3, depth_max=args.depth_max)
    methods = ["raw", "inpaint-telea", "inpaint-ns"] + list(models)
    per = {k: {"masked": [], "whole": []} for k in methods}
    samples = transcg_samples(args.root, args.split)
    empty = 0
    for s in samples:
        ex = prepare(s, opts)
        preds = {"raw": ex.depth, "inpaint-telea": inpaint(ex.depth, ex.mask, cv2.INPAINT_TELEA),
                 "inpaint-ns": inpaint(ex.depth, ex.mask, cv2.INPAINT_NS)}
        for name, model in models.items():
            with torch.no_grad():
                preds[name] = model(torch.from_numpy(ex.rgb)[None], torch.from_numpy(ex.depth)[None])[0].numpy()
        zero = ex.gt >= 0.01
        m = zero & (ex.mask > 0)
        empty += int(not m.any())
        for name, p in preds.items():
            fm = frame_metrics(p, ex.gt, m)
            if fm is not None:
                per[name]["masked"].append(fm)
            fw = frame_metrics(p, ex.gt, zero)
            if fw is not None:
                per[name]["whole"].append(fw)
    result = {"root": args.root, "split": args.split, "frames": len(samples), "empty_mask": empty, "methods": {}}
    for name in methods:
        result["methods"][name] = {region: {k: float(np.mean([f[k] for f in lst])) for k in KEYS}
                                   for region, lst in per[name].items() if lst}
    print(f"{len(samples)} frames ({empty} with an empty mask, excluded), transcg protocol, 320x240")
    for region in ("masked", "whole"):
        print(f"\n{region:<8} " + "".join(f"{k:>10}" for k in KEYS))
        for name in methods:
            r = result["methods"][name].get(region)
            if r:
                print(f"{name:<16}" + "".join(f"{r[k]:10.4f}" if k in ("rmse", "rel", "mae") else f"{r[k]:10.2f}"
                                             for k in KEYS))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
