#!/usr/bin/env python3
"""Model input preprocessing per preset: hdc-eval's main job running a model must give the
prediction the upstream pipeline gives.

Runs `hdc-eval --weights demo=FILE.h5` on a synthetic TransCG set under --protocol tdcnet-code
(RGB converted to float32 first, then bilinear to 320x240: TDCNet's loaders) and transcg-code
(float32, nearest: TransCG's process_data), then, for each frame, builds the input the upstream
way with numpy/cv2 (np.float32 image, cv2.resize, / 255; depth nearest to 320x240 and 0..10 m)
and runs the PyTorch reference module (tools/hdc_models) on it. The saved predictions must match
to --tolerance metres; the same model on the 8-bit-resized input (hdc-eval's default rule) is
printed beside it, to show the size of the effect.

Usage: model_input_reference.py --hdc-eval EXE --weights FILE.h5 --workdir DIR [--tolerance 1e-6]
"""
import argparse
import json
import os
import subprocess
import sys

import cv2
import h5py
import numpy as np
import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "tools"))
sys.path.insert(0, HERE)
from hdc_models.weights_io import load_model  # noqa: E402  (our own reference module)
from upstream_presets_reference import frames_of  # noqa: E402  (the loader's frame order)


def nearest(a, w, h):
    ys = (np.arange(h) * a.shape[0]) // h
    xs = (np.arange(w) * a.shape[1]) // w
    return a[ys][:, xs]


def upstream_input(root, fid, rgb_rule):
    scene, persp, cam = fid.split("/")
    c = 1 if cam == "d435" else 2
    base = os.path.join(root, scene, persp)
    bgr = cv2.imread(os.path.join(base, f"rgb{c}.png"), cv2.IMREAD_COLOR)
    rgb8 = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)
    if rgb_rule == "f32-bilinear":  # np.array(Image.open(..), dtype=np.float32); cv2.resize
        rgb = cv2.resize(rgb8.astype(np.float32), (320, 240), interpolation=cv2.INTER_LINEAR)
    elif rgb_rule == "f32-nearest":
        rgb = nearest(rgb8.astype(np.float32), 320, 240)
    else:  # u8-bilinear: resize the 8-bit image, then convert
        rgb = cv2.resize(rgb8, (320, 240), interpolation=cv2.INTER_LINEAR).astype(np.float32)
    rgb = (rgb / np.float32(255.0)).transpose(2, 0, 1)
    depth = cv2.imread(os.path.join(base, f"depth{c}.png"), cv2.IMREAD_UNCHANGED)
    depth = nearest(depth.astype(np.float32), 320, 240) / np.float32(1000.0 if c == 1 else 4000.0)
    depth = np.where((depth < 0) | (depth > 10.0), 0, depth).astype(np.float32)
    return np.ascontiguousarray(rgb, np.float32), depth


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hdc-eval", required=True)
    ap.add_argument("--weights", required=True)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--tolerance", type=float, default=1e-6)
    a = ap.parse_args()
    torch.set_num_threads(2)
    root = os.path.join(a.workdir, "transcg")
    subprocess.run([a.hdc_eval, "synth", "--layout", "transcg", "--scenes", "1", "--perspectives",
                    "1", "--out", root], check=True, capture_output=True)
    ids = [f for f in frames_of(root) if f.endswith("/d435")]  # one frame keeps CI cheap
    model, _ = load_model(a.weights)  # eval mode
    failures = 0
    for protocol, rule in (("tdcnet-code", "f32-bilinear"), ("transcg-code", "f32-nearest")):
        out = os.path.join(a.workdir, protocol)
        r = subprocess.run([a.hdc_eval, "--dataset", "transcg", "--root", root, "--split", "all",
                            "--camera", "d435", "--protocol", protocol, "--weights",
                            "demo=" + a.weights, "--threads", "2", "--no-report", "--out", out],
                           capture_output=True, text=True)
        if r.returncode != 0:
            print(r.stdout + r.stderr)
            return 1
        with h5py.File(os.path.join(out, "predictions.h5"), "r") as h:
            saved = {fid: h["demo"][fid][()] for fid in ids}
        for fid in ids:
            with torch.no_grad():
                preds = {}
                for k in (rule, "u8-bilinear"):
                    rgb, depth = upstream_input(root, fid, k)
                    preds[k] = model(torch.from_numpy(rgb)[None],
                                     torch.from_numpy(depth)[None]).numpy().reshape(240, 320)
            exact = float(np.abs(saved[fid] - preds[rule]).max())
            other = float(np.abs(saved[fid] - preds["u8-bilinear"]).max())
            ok = exact <= a.tolerance
            failures += 0 if ok else 1
            print(f"{'ok  ' if ok else 'FAIL'} {protocol} {fid}: |hdc-eval - upstream ({rule})| max "
                  f"{exact:.3g} m; against the 8-bit-resized input {other:.3g} m")
    if failures:
        print(f"{failures} frame(s) differ by more than {a.tolerance} m")
        return 1
    print("OK: model input follows each preset's upstream pipeline")
    return 0


if __name__ == "__main__":
    sys.exit(main())
