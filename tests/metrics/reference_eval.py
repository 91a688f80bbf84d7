#!/usr/bin/env python3
"""Independent numpy re-computation of an hdc-eval OUTDIR, for the end-to-end tests.

Reads the dataset files itself with cv2 / numpy (not through hdc-eval's readers), applies the
protocol written in OUTDIR/summary.json, and checks:
  * method `raw`: every per-frame row of per_frame.csv and the dataset values in summary.json
    (metrics, whole_image, pooled, depth_bins), to 1e-6 relative; and, when OUTDIR/predictions.h5
    holds them, that the saved raw predictions equal numpy's prepared input exactly;
  * method `inpaint` (when present, needs its group in OUTDIR/predictions.h5): cv2.inpaint with the
    documented procedure (holes = depth == 0 OR mask, Navier-Stokes, radius 5) reproduces the
    saved predictions, and scoring the saved predictions with numpy reproduces summary.json.
Prints one line per failed check and exits 1 if any failed.

Usage: reference_eval.py --dataset transcg|cleargrasp --root DIR --outdir OUTDIR
"""
import argparse
import csv
import json
import math
import os
import sys

os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")
import cv2  # noqa: E402
import numpy as np  # noqa: E402

KEYS = ["rmse", "rel", "mae", "d105", "d110", "d125"]
failures = []


def check(what, ours, theirs, rel_tol=1e-6, abs_tol=1e-9):
    if theirs is None or ours is None:
        if theirs != ours:
            failures.append(f"{what}: numpy {ours!r}, hdc-eval {theirs!r}")
        return
    if not math.isclose(ours, theirs, rel_tol=rel_tol, abs_tol=abs_tol):
        failures.append(f"{what}: numpy {ours!r}, hdc-eval {theirs!r}")


def nearest(a, w, h):
    """floor(x * W_src / W_dst) in exact integer arithmetic (the protocol's nearest rule)."""
    ys = (np.arange(h) * a.shape[0]) // h
    xs = (np.arange(w) * a.shape[1]) // w
    return a[ys][:, xs]


def read_exr_depth(path):
    img = cv2.imread(path, cv2.IMREAD_UNCHANGED | cv2.IMREAD_ANYDEPTH)
    if img is None:
        raise RuntimeError(f"cannot read {path}")
    if img.ndim == 3:
        img = img[:, :, 2]  # cv2 returns B, G, R: channel R
    img = img.astype(np.float32)
    img[~np.isfinite(img)] = 0
    img[img < 0] = 0
    return img


def read_mask(path):
    m = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if m is None:
        raise RuntimeError(f"cannot read {path}")
    if m.ndim == 3:
        m = m[:, :, 2]  # the first channel as stored (R)
    return (m > 0).astype(np.uint8) * 255


def load_frame(dataset, root, frame_id):
    """(raw, gt, mask) at native resolution as float32 metres / uint8 0-255."""
    if dataset == "transcg":
        scene, persp, cam = frame_id.split("/")
        c = 1 if cam == "d435" else 2
        units = np.float32(1000 if c == 1 else 4000)
        base = os.path.join(root, scene, persp)

        def depth(name):
            v = cv2.imread(os.path.join(base, name), cv2.IMREAD_UNCHANGED)
            if v is None or v.dtype != np.uint16:
                raise RuntimeError(f"bad depth {base}/{name}")
            return v.astype(np.float32) / units  # float32 division, as the official loaders

        return (depth(f"depth{c}.png"), depth(f"depth{c}-gt.png"),
                read_mask(os.path.join(base, f"depth{c}-gt-mask.png")))
    prefix = os.path.join(root, frame_id)
    return (read_exr_depth(prefix + "-transparent-depth-img.exr"),
            read_exr_depth(prefix + "-opaque-depth-img.exr"), read_mask(prefix + "-mask.png"))


def to_score(p, a):
    """The protocol's resize chain: the loader size first where it has one."""
    w, h = p["score_width"], p["score_height"]
    lw, lh = p.get("loader_width", 0), p.get("loader_height", 0)
    if lw > 0 and a.shape[:2] != (h, w):
        a = nearest(a, lw, lh)
    return nearest(a, w, h)


def prepare(p, raw, gt, mask):
    gt = to_score(p, gt).astype(np.float32).copy()
    mask = to_score(p, mask)
    gt[~np.isfinite(gt) | (gt < 0)] = 0
    lo, hi = np.float32(p["gt_min_depth"]), np.float32(p["gt_max_depth"])
    if lo > 0:
        gt[gt < lo] = 0
    if hi > 0:
        gt[gt > hi] = 0
    vmin = np.float32(p["valid_gt_min"])
    valid = (gt >= vmin) if p["valid_gt_min_inclusive"] else (gt > vmin)
    valid &= gt > 0
    obj = valid & (mask > 0)
    d = to_score(p, raw).astype(np.float32).copy()
    d[~np.isfinite(d) | (d < 0)] = 0
    d[d < np.float32(p["input_min_depth"])] = 0
    imax = np.float32(p["input_max_depth"])
    if imax > 0:
        d[d > imax] = imax if p["input_above_max"] == "clamp" else 0
    return gt, valid, obj, mask, d


def pixel_terms(pred, gt, sel, thresholds):
    g = gt[sel].astype(np.float64)
    d = pred[sel].astype(np.float64)
    invalid = ~(np.isfinite(d) & (d > 0))
    d[invalid] = 0
    e = np.abs(d - g)
    with np.errstate(divide="ignore"):
        ratio = np.where(invalid, np.inf, np.maximum(d / g, g / np.where(invalid, 1, d)))
    return {"n": g.size, "sq": (e * e).sum(), "abs": e.sum(), "rel": (e / g).sum(),
            "w": [int((ratio < t).sum()) for t in thresholds], "g": g, "e": e, "ratio": ratio}


def values(n, sq, ab, rl, w):
    if n == 0:
        return None
    return {"rmse": math.sqrt(sq / n), "rel": rl / n, "mae": ab / n,
            "d105": 100.0 * w[0] / n, "d110": 100.0 * w[1] / n, "d125": 100.0 * w[2] / n}


def score_method(name, preds, frames, refs, p, summary, per_frame):
    th = p["thresholds"]
    edges = p["depth_bin_edges"]
    rule = p["empty_mask_rule"]
    empty_value = {"zero-error-full-delta": 100, "zero-error-zero-delta": 0}.get(rule)
    means = {"metrics": [], "whole_image": []}
    empty = 0
    pooled = {"n": 0, "sq": 0.0, "abs": 0.0, "rel": 0.0, "w": [0, 0, 0]}
    bins = [{"n": 0, "sq": 0.0, "abs": 0.0, "rel": 0.0, "w": [0, 0, 0]} for _ in edges[:-1]]
    for fid in frames:
        gt, valid, obj, _, _ = refs[fid]
        pred = preds[fid]
        for key, sel in (("metrics", obj), ("whole_image", valid)):
            t = pixel_terms(pred, gt, sel, th)
            v = values(t["n"], t["sq"], t["abs"], t["rel"], t["w"])
            if key == "metrics":
                row = per_frame.get((name, fid))
                if row is None:
                    failures.append(f"{name} {fid}: no row in per_frame.csv")
                else:
                    check(f"{name} {fid} pixels", float(t["n"]), float(row["pixels"]), 0, 0)
                    for k in KEYS:
                        check(f"{name} {fid} {k}", None if v is None else v[k],
                              None if row[k] == "" else float(row[k]))
                if v is None:
                    empty += 1
                for acc, ks in ((pooled, None),):
                    acc["n"] += t["n"]
                    acc["sq"] += t["sq"]
                    acc["abs"] += t["abs"]
                    acc["rel"] += t["rel"]
                    acc["w"] = [a + b for a, b in zip(acc["w"], t["w"])]
                if len(edges) >= 2:
                    g = t["g"]
                    inside = (g >= edges[0]) & (g <= edges[-1])
                    k_of = np.clip(np.searchsorted(edges, g, side="right") - 1, 0, len(edges) - 2)
                    for k in range(len(edges) - 1):
                        s = inside & (k_of == k)
                        b = bins[k]
                        e = t["e"][s]
                        b["n"] += int(s.sum())
                        b["sq"] += (e * e).sum()
                        b["abs"] += e.sum()
                        b["rel"] += (e / g[s]).sum()
                        b["w"] = [a + int((t["ratio"][s] < tt).sum()) for a, tt in zip(b["w"], th)]
            if v is None:
                if rule == "nan":
                    means[key].append(None)
                elif empty_value is not None:
                    means[key].append({"rmse": 0, "rel": 0, "mae": 0, "d105": empty_value,
                                       "d110": empty_value, "d125": empty_value})
                continue
            means[key].append(v)
    m = summary["methods"][name]
    check(f"{name} empty_mask", float(empty), float(m["empty_mask"]), 0, 0)
    for key in ("metrics", "whole_image"):
        rows = means[key]
        check(f"{name} {key} frames", float(len(rows)),
              float(m["frames"] if key == "metrics" else m["whole_image_frames"]), 0, 0)
        for k in KEYS:
            ours = sum(r[k] for r in rows) / len(rows) if rows and None not in rows else None
            theirs = m[key][k] if m[key] is not None else None
            check(f"{name} {key} {k}", ours, theirs)
    pv = values(pooled["n"], pooled["sq"], pooled["abs"], pooled["rel"], pooled["w"])
    for k in KEYS:
        check(f"{name} pooled {k}", None if pv is None else pv[k],
              None if m["pooled"] is None else m["pooled"][k])
    for k, b in enumerate(bins):
        their = m["depth_bins"][k]
        check(f"{name} bin {k} pixels", float(b["n"]), float(their["pixels"]), 0, 0)
        bv = values(b["n"], b["sq"], b["abs"], b["rel"], b["w"])
        for key in KEYS:
            check(f"{name} bin {k} {key}", None if bv is None else bv[key], their[key])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dataset", required=True)
    ap.add_argument("--root", required=True)
    ap.add_argument("--outdir", required=True)
    a = ap.parse_args()
    with open(os.path.join(a.outdir, "summary.json")) as f:
        summary = json.load(f)
    p = summary["protocol"]
    with open(os.path.join(a.outdir, "frames.csv")) as f:
        frames = [r["frame_id"] for r in csv.DictReader(f)]
    with open(os.path.join(a.outdir, "per_frame.csv")) as f:
        per_frame = {(r["method"], r["frame_id"]): r for r in csv.DictReader(f)}
    if len(frames) != summary["frames_total"]:
        failures.append("frames.csv and summary.json disagree on the frame count")

    refs, raw_pred = {}, {}
    for fid in frames:
        raw, gt, mask = load_frame(a.dataset, a.root, fid)
        refs[fid] = prepare(p, raw, gt, mask)
        raw_pred[fid] = refs[fid][4]

    saved = {}
    store = os.path.join(a.outdir, "predictions.h5")
    if os.path.exists(store):
        import h5py
        with h5py.File(store, "r") as h:
            for name in ("raw", "inpaint"):
                if name in h:
                    saved[name] = {fid: h[name][fid][()] for fid in frames}

    if "raw" in summary["methods"]:
        score_method("raw", raw_pred, frames, refs, p, summary, per_frame)
        if "raw" in saved:
            for fid in frames:
                if not np.array_equal(saved["raw"][fid], raw_pred[fid]):
                    failures.append(f"raw {fid}: saved prediction differs from numpy's input")
    if "inpaint" in summary["methods"]:
        if "inpaint" not in saved:
            failures.append("inpaint: OUTDIR/predictions.h5 has no inpaint group (use --save-predictions)")
        else:
            for fid in frames:
                _, _, _, mask, d = refs[fid]
                holes = ((d == 0) | (mask > 0)).astype(np.uint8) * 255
                if holes.all():
                    ours = np.zeros_like(d)
                else:
                    ours = cv2.inpaint(d, holes, 5, cv2.INPAINT_NS)
                diff = float(np.abs(ours - saved["inpaint"][fid]).max())
                if diff > 1e-6:
                    failures.append(f"inpaint {fid}: cv2.inpaint differs by {diff} m")
            score_method("inpaint", saved["inpaint"], frames, refs, p, summary, per_frame)

    for line in failures[:50]:
        print("MISMATCH " + line)
    if failures:
        print(f"{len(failures)} mismatches")
        return 1
    print(f"OK: {len(frames)} frames, methods {', '.join(summary['methods'])} match numpy")
    return 0


if __name__ == "__main__":
    sys.exit(main())
