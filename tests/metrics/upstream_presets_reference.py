#!/usr/bin/env python3
"""Scores the same predictions under `transcg` and `tdcnet-code` with hdc-eval and with an
independent numpy implementation of each, written from the rules (never importing upstream code):

  transcg      spec/protocols.md `transcg` (TransCG paper): 1280x720 -> 320x240 nearest, GT and
               input outside 0.3..1.5 m -> 0, M = mask AND GT >= 0.01 m, an empty M is left out
               of the mean and counted, a prediction <= 0 scores as 0.
  tdcnet-code  TDCNet test.py + configs/inference.yaml: the loader brings every image to 320x240
               (nearest, utils/data_preparation.py process_data/process_depth with depth 0..10 m),
               zero_mask = GT >= 0.01; utils/metrics.py resizes prediction, GT, zero_mask and mask
               to 256x144 (nearest), ANDs both masks with GT > 0, and divides every sum by
               (count + 1e-8), so an empty M gives error 0 and deltas 0 %; thresholds
               max(pred / (gt + 1e-8), gt / pred) < delta; dataset value = mean of frame values.

The synthetic TransCG-layout frames (hdc-eval synth at 1280x720, three of them rewritten) hit
each rule: an empty object mask, GT depths outside 0.3..1.5 m, and prediction/GT ratios exactly
on the 1.25 threshold. The threshold frame uses GT 0.5 m and predictions 0.625 m: 500 mm and
2000 quarter-mm decode to exactly 0.5 whether a reader divides or multiplies by the reciprocal,
and 0.625 / 0.5 is exactly 1.25 in float32 and float64, so the frame tests the threshold rule
(strictly below) and not the decoding.

Prints one line per mismatch; exits 1 if any, else prints OK.
Usage: upstream_presets_reference.py --hdc-eval EXE --workdir DIR
"""
import argparse
import csv
import json
import math
import os
import subprocess
import sys

import cv2
import numpy as np

from reference_checks import KEYS, THRESHOLDS, close, fail, failures, nearest  # noqa: E402,F401


def frames_of(root):
    """Frame ids in the TransCG loader's order for split 'all' (train + test, ascending)."""
    with open(os.path.join(root, "metadata.json")) as f:
        meta = json.load(f)
    ids = []
    for scene in sorted(set(meta["train"]) | set(meta["test"])):
        with open(os.path.join(root, f"scene{scene}", "metadata.json")) as f:
            sm = json.load(f)
        ids += [f"scene{scene}/{p}/d435" for p in sm["D435_valid_perspective_list"]]
        ids += [f"scene{scene}/{p}/l515" for p in sm["L515_valid_perspective_list"]]
    return ids


def paths(root, fid):
    scene, persp, cam = fid.split("/")
    c = 1 if cam == "d435" else 2
    base = os.path.join(root, scene, persp)
    return (os.path.join(base, f"depth{c}.png"), os.path.join(base, f"depth{c}-gt.png"),
            os.path.join(base, f"depth{c}-gt-mask.png"), 1000.0 if c == 1 else 4000.0)


def write_u16(path, metres, scale):
    assert cv2.imwrite(path, np.round(metres * scale).astype(np.uint16))


def craft(root, ids):
    """Rewrites the first three D435 frames; returns {rule: frame id}."""
    d435 = [f for f in ids if f.endswith("/d435")]
    h, w = 720, 1280
    yy, xx = np.mgrid[0:h, 0:w]
    box = (yy >= 200) & (yy < 520) & (xx >= 320) & (xx < 960)
    crafted = {}
    # Empty mask: the frame keeps its synthetic depth, the object mask is all zeros.
    raw_p, gt_p, mask_p, scale = paths(root, d435[0])
    assert cv2.imwrite(mask_p, np.zeros((h, w), np.uint8))
    crafted["empty"] = d435[0]
    # Out of range: object thirds at 0.25 m, 0.8 m and 2.0 m, table at 1.2 m.
    raw_p, gt_p, mask_p, scale = paths(root, d435[1])
    gt = np.full((h, w), 1.2)
    gt[box & (xx < 533)] = 0.25
    gt[box & (xx >= 533) & (xx < 746)] = 0.8
    gt[box & (xx >= 746)] = 2.0
    write_u16(gt_p, gt, scale)
    write_u16(raw_p, gt * 1.02, scale)
    assert cv2.imwrite(mask_p, box.astype(np.uint8) * 255)
    crafted["range"] = d435[1]
    # Threshold: GT 0.5 m on the object, 1.0 m around it (predictions set in predictions()).
    raw_p, gt_p, mask_p, scale = paths(root, d435[2])
    gt = np.where(box, 0.5, 1.0)
    write_u16(gt_p, gt, scale)
    write_u16(raw_p, gt, scale)
    assert cv2.imwrite(mask_p, box.astype(np.uint8) * 255)
    crafted["threshold"] = d435[2]
    return crafted


def load(root, fid):
    raw_p, gt_p, mask_p, scale = paths(root, fid)
    raw = cv2.imread(raw_p, cv2.IMREAD_UNCHANGED).astype(np.float32) / np.float32(scale)
    gt = cv2.imread(gt_p, cv2.IMREAD_UNCHANGED).astype(np.float32) / np.float32(scale)
    mask = cv2.imread(mask_p, cv2.IMREAD_UNCHANGED)
    if mask.ndim == 3:
        mask = mask[:, :, 0]
    return raw, gt, mask > 0


def predictions(root, ids, crafted, out):
    """One 320x240 float32 prediction per frame (what a TransCG-family model outputs)."""
    preds = {}
    for k, fid in enumerate(ids):
        _, gt, _ = load(root, fid)
        g = nearest(gt, 320, 240)
        yy, xx = np.mgrid[0:240, 0:320]
        factor = 0.92 + 0.25 * (((xx * 7 + yy * 13 + k * 5) % 31) / 30.0)
        p = (g * factor).astype(np.float32)
        p[(xx + 3 * yy + k) % 17 == 0] = 0.0  # a few failed pixels
        if fid == crafted["threshold"]:
            # On the object (GT 0.5): 0.625 (ratio exactly 1.25, outside every threshold) on even
            # columns, 0.52 (ratio 1.04, inside) on odd ones; 1.0 around it.
            p = np.where(g == np.float32(0.5), np.where(xx % 2 == 0, 0.625, 0.52), 1.0)
            p = p.astype(np.float32)
        if fid == crafted["range"]:
            p = np.where(g > 0, g * np.float32(1.01), 0).astype(np.float32)
        path = os.path.join(out, fid + ".npy")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        np.save(path, np.ascontiguousarray(p))
        preds[fid] = p
    return preds


def transcg_frame(raw, gt, mask, pred):
    """Paper protocol `transcg` for one frame: object-set sums, or None for an empty set."""
    g = nearest(gt, 320, 240).astype(np.float64)
    m = nearest(mask, 320, 240)
    g[(g < 0.3) | (g > 1.5)] = 0
    sel = m & (g >= np.float32(0.01)) & (g > 0)
    return sums(pred.astype(np.float64)[sel], g[sel], eps=0.0)


def tdcnet_frame(raw, gt, mask, pred):
    """TDCNet code for one frame (see the module docstring)."""
    g = nearest(gt, 320, 240).astype(np.float32)  # loader: image_size (320, 240)
    m = nearest(mask, 320, 240)
    g[np.isnan(g)] = 0
    g = np.where(g < 0.0, 0, g)
    g = np.where(g > 10.0, 0, g).astype(np.float32)
    zero = g >= 0.01
    g2 = nearest(g, 256, 144).astype(np.float64)  # metrics: Resize([144, 256])
    zero2 = nearest(zero, 256, 144) & (g2 > 0)
    m2 = nearest(m, 256, 144) & (g2 > 0)
    p2 = nearest(pred, 256, 144).astype(np.float64)
    sel = m2 & zero2
    out = sums(p2[sel], g2[sel], eps=1e-8)
    # The thresholds as upstream evaluates them: float32 tensors, so gt + 1e-8 is gt itself
    # above 0.25 m (half an ulp there exceeds 1e-8) and 0.625 / 0.5 stays exactly 1.25.
    d32, g32 = p2[sel].astype(np.float32), g2[sel].astype(np.float32)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.maximum(d32 / (g32 + np.float32(1e-8)), g32 / d32)
    for k, t in zip(KEYS[3:], THRESHOLDS):
        out[k] = 100.0 * int((ratio < np.float32(t)).sum()) / (sel.sum() + 1e-8)
    return out


def sums(d, g, eps):
    n = d.size
    if eps == 0.0:  # the paper protocol: invalid predictions score as 0, empty sets are None
        if n == 0:
            return None
        d = np.where(np.isfinite(d) & (d > 0), d, 0.0)
    e = np.abs(d - g)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.maximum(d / (g + eps), np.where(d > 0, g / np.where(d > 0, d, 1), np.inf))
    denom = n + eps
    return {"pixels": n, "rmse": math.sqrt((e * e).sum() / denom), "rel": (e / (g + eps)).sum() / denom,
            "mae": e.sum() / denom,
            **{k: 100.0 * int((ratio < t).sum()) / denom for k, t in zip(KEYS[3:], THRESHOLDS)}}


def run(exe, args):
    r = subprocess.run([exe] + args, capture_output=True, text=True)
    if r.returncode != 0:
        print(r.stdout + r.stderr)
        raise SystemExit(f"hdc-eval {' '.join(args)} failed")
    return r.stdout


def compare(name, ids, ours, outdir):
    with open(os.path.join(outdir, "summary.json")) as f:
        summary = json.load(f)
    with open(os.path.join(outdir, "per_frame.csv")) as f:
        rows = {r["frame_id"]: r for r in csv.DictReader(f) if r["method"] == "model"}
    m = summary["methods"]["model"]
    counted = [ours[f] for f in ids if ours[f] is not None]
    empty = sum(1 for f in ids if ours[f] is None or ours[f]["pixels"] == 0)
    if m["empty_mask"] != empty:
        fail(f"{name}: empty_mask numpy {empty}, hdc-eval {m['empty_mask']}")
    if m["frames"] != len(counted):
        fail(f"{name}: frames numpy {len(counted)}, hdc-eval {m['frames']}")
    for k in KEYS:
        mean = sum(v[k] for v in counted) / len(counted)
        if not close(mean, m["metrics"][k]):
            fail(f"{name}: {k} numpy {mean!r}, hdc-eval {m['metrics'][k]!r}")
    for f in ids:
        v, row = ours[f], rows.get(f)
        if row is None:
            fail(f"{name} {f}: no per_frame.csv row")
            continue
        n = 0 if v is None else v["pixels"]
        if int(row["pixels"]) != n:
            fail(f"{name} {f}: pixels numpy {n}, hdc-eval {row['pixels']}")
        if n:
            for k in KEYS:
                if not close(v[k], float(row[k])):
                    fail(f"{name} {f}: {k} numpy {v[k]!r}, hdc-eval {row[k]}")
    return summary


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hdc-eval", required=True)
    ap.add_argument("--workdir", required=True)
    a = ap.parse_args()
    root = os.path.join(a.workdir, "transcg")
    run(a.hdc_eval, ["synth", "--layout", "transcg", "--scenes", "2", "--perspectives", "2",
                     "--width", "1280", "--height", "720", "--out", root])
    ids = frames_of(root)
    crafted = craft(root, ids)
    preds = predictions(root, ids, crafted, os.path.join(a.workdir, "pred"))
    frames = {f: load(root, f) for f in ids}
    results = {}
    for name, fn in (("transcg", transcg_frame), ("tdcnet-code", tdcnet_frame)):
        out = os.path.join(a.workdir, name)
        run(a.hdc_eval, ["--dataset", "transcg", "--root", root, "--split", "all", "--protocol",
                         name, "--pred", "model=" + os.path.join(a.workdir, "pred"), "--threads",
                         "2", "--no-report", "--out", out])
        ours = {f: fn(*frames[f], preds[f]) for f in ids}
        results[name] = ours
        s = compare(name, ids, ours, out)
        if s["protocol"]["name"] != name:
            fail(f"{name}: summary.json names protocol {s['protocol']['name']}")

    # Each rule, checked directly on the frame built for it.
    t, c = results["transcg"], results["tdcnet-code"]
    e = crafted["empty"]
    if t[e] is not None:
        fail("empty-mask frame: transcg should have no scored pixel")
    if c[e] is None or c[e]["pixels"] != 0 or any(c[e][k] != 0.0 for k in KEYS):
        fail("empty-mask frame: tdcnet-code should count it with every value 0")
    r = crafted["range"]
    # transcg keeps only the 0.8 m third; tdcnet-code keeps all three (0..10 m).
    if not (t[r] and c[r] and c[r]["pixels"] > 2.5 * t[r]["pixels"] * (256 * 144) / (320 * 240)):
        fail(f"range frame: pixel counts transcg {t[r] and t[r]['pixels']}, tdcnet-code "
             f"{c[r] and c[r]['pixels']}")
    th = crafted["threshold"]
    for name, v in (("transcg", t[th]), ("tdcnet-code", c[th])):
        if v is None or v["d125"] >= 60.0 or v["d125"] <= 40.0 or v["d105"] != v["d125"]:
            fail(f"threshold frame ({name}): ratios of exactly 1.25 must fall outside, 1.04 "
                 f"inside: {v}")
    for line in failures[:60]:
        print("MISMATCH " + line)
    if failures:
        print(f"{len(failures)} mismatches")
        return 1
    print(f"OK: {len(ids)} frames, transcg and tdcnet-code match numpy "
          f"(empty-mask, range and threshold frames: {', '.join(crafted.values())})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
