#!/usr/bin/env python3
"""Scores predictions on synthetic DREDS frames under `dreds-code` with hdc-eval and with an
independent numpy implementation of SwinDRNet's rules (written from them, never importing
upstream code):

  datasets/datasets.py   augs_test: every map (depth, instance map) nearest-resized to 224x224;
                         the instance region = pixels of transparent (2) or specular (3) instances
                         (the class's default material_valid).
  utils/metrics_depth_restoration.py  get_metrics_depth_restoration_inference(gt, pred, 224, 126,
                         mask): F.interpolate(size=[224, 126], mode='nearest') = 224 rows by 126
                         columns; GT NaN/Inf -> 0; valid = GT > 0 AND mask; per image
                         delta = max(gt/pred, pred/gt) < 1.05/1.10/1.25, RMSE, AbsRel, MAE; an
                         image with no valid pixel is skipped (num_valid).
  trainer.py inference() per-image sums / number of images with a valid pixel, per region:
                         instance (hdc-eval's headline) and no mask (hdc-eval's whole image).

Four frames are rewritten to hit a rule each: `columns` (prediction errors that change along the
columns and between the left and right halves, so scoring at 126 rows by 224 columns would
differ; the script checks that it does), `empty` (every instance diffuse: no instance pixel),
`nonfinite` (NaN, +Inf and -Inf GT blocks on the objects) and `zero` (predictions 0 on part of
the objects: inf ratio, a delta miss, error = GT).

Prints one line per mismatch; exits 1 if any, else prints OK.
Usage: dreds_code_reference.py --hdc-eval EXE --workdir DIR [--dump DIR]
  --dump writes each frame's 224x224 GT, prediction and instance mask (npz) for other checks.
"""
import argparse
import csv
import glob
import json
import math
import os
import subprocess
import sys

os.environ["OPENCV_IO_ENABLE_OPENEXR"] = "1"
import cv2  # noqa: E402
import numpy as np  # noqa: E402

from reference_checks import KEYS, THRESHOLDS, close, fail, failures, nearest  # noqa: E402,F401


def read_exr(path):
    a = cv2.imread(path, cv2.IMREAD_ANYCOLOR | cv2.IMREAD_ANYDEPTH)
    assert a is not None, path
    return a


def materials(meta_path):
    out = {}
    with open(meta_path) as f:
        for line in f:
            w = line.split()
            if len(w) > 5:
                out[int(w[0])] = int(w[5])
            elif len(w) == 3:
                out[int(w[0])] = int(w[2])
    return out


def load(scene_dir, prefix):
    base = os.path.join(scene_dir, prefix)
    gt = read_exr(base + "_depth_120.exr")
    gt = (gt[:, :, 0] if gt.ndim == 3 else gt).astype(np.float32)
    ids_f = cv2.imread(base + "_mask.exr", cv2.IMREAD_UNCHANGED)[:, :, 2]  # cv2 BGR: R is 2
    ids = np.array(ids_f * np.float32(255), dtype=np.int32)
    mat = materials(base + "_meta.txt")
    inst = np.zeros(ids.shape, bool)
    for i, m in mat.items():
        if m in (2, 3):
            inst |= ids == i
    return gt, inst


def region_metrics(gt, pred, region):
    """One image of get_metrics_depth_restoration_inference; None if no valid pixel."""
    g = gt.astype(np.float32).copy()
    g[~np.isfinite(g)] = 0
    sel = (g > 0) & region
    if not sel.any():
        return None
    gi, pi = g[sel], pred.astype(np.float32)[sel]
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.maximum(gi / pi, pi / gi)  # float32 as the tensors upstream
    g64, p64 = gi.astype(np.float64), pi.astype(np.float64)
    e = np.abs(g64 - p64)
    out = {"pixels": int(sel.sum()), "rmse": math.sqrt((e * e).mean()), "rel": (e / g64).mean(),
           "mae": e.mean()}
    for k, t in zip(KEYS[3:], THRESHOLDS):
        out[k] = 100.0 * float((ratio < np.float32(t)).mean())
    return out


def score(gt224, pred224, inst224, rows=224, cols=126):
    g = nearest(gt224, cols, rows)
    p = nearest(pred224, cols, rows)
    m = nearest(inst224, cols, rows)
    return {"instance": region_metrics(g, p, m), "total": region_metrics(g, p, np.ones_like(m)),
            "background": region_metrics(g, p, ~m)}


def run(exe, args):
    r = subprocess.run([exe] + args, capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout + r.stderr)
        raise SystemExit(f"hdc-eval {' '.join(args)} failed")
    return r.stdout


def write_gt(path, gt):
    assert cv2.imwrite(path, np.dstack([gt, gt, gt]).astype(np.float32))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hdc-eval", required=True)
    ap.add_argument("--workdir", required=True)
    ap.add_argument("--dump")
    a = ap.parse_args()
    root = os.path.join(a.workdir, "dreds")
    run(a.hdc_eval, ["synth", "--layout", "dreds", "--scenes", "2", "--perspectives", "3",
                     "--width", "640", "--height", "360", "--out", root])
    split = os.path.join(root, "DREDS-CatKnown", "test")
    files = sorted(glob.glob(os.path.join(split, "*", "*_color.png")))
    ids = [os.path.relpath(f, split)[: -len("_color.png")] for f in files]
    assert len(ids) >= 5, ids
    crafted = {"columns": ids[0], "empty": ids[1], "nonfinite": ids[2], "zero": ids[3]}

    # empty: every instance diffuse (material 0) in meta.txt.
    meta = os.path.join(split, crafted["empty"] + "_meta.txt")
    with open(meta) as f:
        lines = [ln.split() for ln in f if ln.strip()]
    with open(meta, "w") as f:
        for w in lines:
            w[5 if len(w) > 5 else 2] = "0"
            f.write(" ".join(w) + "\n")
    # nonfinite: NaN, +Inf, -Inf blocks across the image centre (where the objects are).
    gt_path = os.path.join(split, crafted["nonfinite"] + "_depth_120.exr")
    gt = read_exr(gt_path)[:, :, 0].copy()
    gt[100:260, 160:280] = np.nan
    gt[100:260, 280:400] = np.inf
    gt[100:260, 400:480] = -np.inf
    write_gt(gt_path, gt)

    frames = {f: load(split, f) for f in ids}
    preds = {}
    for k, fid in enumerate(ids):
        gt, inst = frames[fid]
        g = nearest(gt, 224, 224)
        g = np.where(np.isfinite(g), g, 0.7).astype(np.float32)
        yy, xx = np.mgrid[0:224, 0:224]
        # Offset so that no ratio lands on a threshold (ties are not what this test measures).
        factor = 0.9313 + 0.21 * (((xx * 7 + yy * 3 + k * 5) % 29) / 28.0)
        if fid == crafted["columns"]:
            # Left half close, right half far off, both varying with the column.
            factor = np.where(xx < 112, 1.0 + 0.002 * (xx % 9), 1.3 + 0.05 * (xx % 5))
        p = (g * factor).astype(np.float32)
        if fid == crafted["zero"]:
            p[:, 90:150] = 0.0
        path = os.path.join(a.workdir, "pred", fid + ".npy")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        np.save(path, np.ascontiguousarray(p))
        preds[fid] = p

    out = os.path.join(a.workdir, "out")
    pred_dir = os.path.join(a.workdir, "pred")
    run(a.hdc_eval, ["--dataset", "dreds", "--root", root, "--split", "catknown-test",
                     "--protocol", "dreds-code", "--pred", "model=" + pred_dir, "--threads", "2",
                     "--no-report", "--out", out])
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(out, "per_frame.csv")) as f:
        rows = {r["frame_id"]: r for r in csv.DictReader(f) if r["method"] == "model"}
    if summary["protocol"]["name"] != "dreds-code":
        fail(f"summary.json names protocol {summary['protocol']['name']}")
    m = summary["methods"]["model"]

    ours, dump = {}, {}
    for fid in ids:
        gt, inst = frames[fid]
        gt224, inst224 = nearest(gt, 224, 224), nearest(inst, 224, 224)
        ours[fid] = score(gt224, preds[fid], inst224)
        dump[fid] = (gt224, preds[fid], inst224)

    results = {}
    for region, key, frames_key, empty_key in (("instance", "metrics", "frames", "empty_mask"),
                                               ("total", "whole_image", "whole_image_frames",
                                                "whole_image_empty")):
        counted = [ours[f][region] for f in ids if ours[f][region] is not None]
        results[region] = {k: sum(v[k] for v in counted) / len(counted) for k in KEYS}
        results[region]["frames"] = len(counted)
        if m[frames_key] != len(counted):
            fail(f"{region}: frames numpy {len(counted)}, hdc-eval {m[frames_key]}")
        if m[empty_key] != len(ids) - len(counted):
            fail(f"{region}: empty numpy {len(ids) - len(counted)}, hdc-eval {m[empty_key]}")
        for k in KEYS:
            if not close(results[region][k], m[key][k]):
                fail(f"{region}: {k} numpy {results[region][k]!r}, hdc-eval {m[key][k]!r}")
    for fid in ids:
        v, row = ours[fid]["instance"], rows.get(fid)
        if row is None:
            fail(f"{fid}: no per_frame.csv row")
            continue
        n = 0 if v is None else v["pixels"]
        if int(row["pixels"]) != n:
            fail(f"{fid}: pixels numpy {n}, hdc-eval {row['pixels']}")
        if n:
            for k in KEYS:
                if not close(v[k], float(row[k])):
                    fail(f"{fid}: {k} numpy {v[k]!r}, hdc-eval {row[k]}")

    # Each rule on the frame built for it.
    c = crafted["columns"]
    row = rows.get(c)
    wrong = score(*dump[c], rows=126, cols=224)["instance"]
    if row is None or wrong is None or all(
            close(wrong[k], float(row[k]), rel=1e-4) for k in KEYS):
        fail("columns frame: scoring at 126 rows x 224 columns should differ from hdc-eval")
    if ours[crafted["empty"]]["instance"] is not None:
        fail("empty frame: should have no instance pixel")
    if ours[crafted["empty"]]["total"] is None:
        fail("empty frame: should still score the whole image")
    nf_gt = frames[crafted["nonfinite"]][0]
    if not (np.isnan(nf_gt).any() and np.isposinf(nf_gt).any() and np.isneginf(nf_gt).any()):
        fail("nonfinite frame: GT should hold NaN, +Inf and -Inf")
    z = ours[crafted["zero"]]["instance"]
    if z is None or z["d125"] > 90.0:
        fail(f"zero frame: zero predictions should miss every threshold: {z}")

    if a.dump:
        os.makedirs(a.dump, exist_ok=True)
        for i, fid in enumerate(ids):
            g, p, msk = dump[fid]
            np.savez(os.path.join(a.dump, f"{i:02d}.npz"), gt=g, pred=p, mask=msk, frame=fid)
        with open(os.path.join(a.dump, "ours.json"), "w") as f:
            json.dump({"numpy": results, "background": [ours[f]["background"] for f in ids],
                       "hdc_eval": {"instance": m["metrics"], "total": m["whole_image"]}}, f,
                      indent=1)

    for line in failures[:60]:
        print("MISMATCH " + line)
    if failures:
        print(f"{len(failures)} mismatches")
        return 1
    print(f"OK: {len(ids)} DREDS frames, dreds-code matches numpy (instance {m['frames']} frames, "
          f"whole image {m['whole_image_frames']}; crafted {', '.join(crafted.values())})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
