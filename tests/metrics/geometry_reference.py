#!/usr/bin/env python3
"""Independent numpy implementation of hdc-eval's 3D, surface-normal, boundary and
scale/shift-aligned metrics, written from their documented definitions.

Reads DIR/pred.npy, DIR/gt.npy, DIR/mask.npy (float32; mask 0/255) and DIR/hdc.json (the
intrinsics, the Chamfer subsample cap and hdc-eval's values), recomputes everything with numpy
(brute-force nearest neighbours, np.cross, np.linalg.lstsq) and compares. Prints one line per
failed check and exits 1 if any failed, else prints "OK: ...".

Usage: geometry_reference.py DIR
"""
import json
import math
import sys

import numpy as np

failures = []


def check(what, ours, theirs, rel_tol=1e-6, abs_tol=1e-6):
    if not math.isclose(float(ours), float(theirs), rel_tol=rel_tol, abs_tol=abs_tol):
        failures.append(f"{what}: numpy {ours!r}, hdc-eval {theirs!r}")


def valid(d):
    return np.isfinite(d) & (d > 0)


def points(depth, sel, k, cap):
    fx, fy, cx, cy = k
    v, u = np.nonzero(sel)  # row-major order
    if cap and len(v) > cap:
        idx = (np.arange(cap) * len(v)) // cap
        v, u = v[idx], u[idx]
    z = depth[v, u].astype(np.float64)
    return np.stack([(u - cx) * z / fx, (v - cy) * z / fy, z], axis=1).astype(np.float32)


def nearest(a, b):
    a = a.astype(np.float64)
    b = b.astype(np.float64)
    out = np.empty(len(a))
    for i in range(0, len(a), 256):
        d = ((a[i:i + 256, None, :] - b[None, :, :]) ** 2).sum(-1)
        out[i:i + 256] = np.sqrt(d.min(axis=1))
    return out


def normals(depth, k):
    fx, fy, cx, cy = k
    h, w = depth.shape
    v, u = np.mgrid[0:h, 0:w]
    z = depth.astype(np.float64)
    p = np.stack([(u - cx) * z / fx, (v - cy) * z / fy, z], axis=-1)
    n = np.zeros((h, w, 3))
    ok = np.zeros((h, w), bool)
    c = valid(depth)
    ok[1:-1, 1:-1] = c[1:-1, 1:-1] & c[1:-1, 2:] & c[1:-1, :-2] & c[2:, 1:-1] & c[:-2, 1:-1]
    dx = p[1:-1, 2:] - p[1:-1, :-2]
    dy = p[2:, 1:-1] - p[:-2, 1:-1]
    cr = np.cross(dx, dy)
    length = np.linalg.norm(cr, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cr = cr / length[..., None]
    flip = (cr * p[1:-1, 1:-1]).sum(-1) > 0
    cr[flip] *= -1
    inner = ok[1:-1, 1:-1] & (length > 0) & np.isfinite(length)
    n[1:-1, 1:-1][inner] = cr[inner]
    ok[1:-1, 1:-1] = inner
    return n, ok


def boundary(pred, gt, mask, vmask, ratios=(1.05, 1.10, 1.15, 1.20, 1.25)):
    g = gt.astype(np.float64)
    d = pred.astype(np.float64)
    pairs = []
    # (i, j) slices for the four ordered neighbour directions.
    for si, sj in [((slice(None), slice(0, -1)), (slice(None), slice(1, None))),
                   ((slice(None), slice(1, None)), (slice(None), slice(0, -1))),
                   ((slice(0, -1), slice(None)), (slice(1, None), slice(None))),
                   ((slice(1, None), slice(None)), (slice(0, -1), slice(None)))]:
        consider = vmask[si] & vmask[sj] & (mask[si] | mask[sj])
        pok = valid(pred[si]) & valid(pred[sj])
        with np.errstate(invalid="ignore", divide="ignore"):
            gr = g[sj] / g[si]
            pr = d[sj] / d[si]
        pairs.append((consider, gr, pr, pok))
    ps, rs, fs = [], [], []
    for t in ratios:
        tp = pe = ge = 0
        for consider, gr, pr, pok in pairs:
            ge_m = consider & (gr > t)
            pe_m = consider & pok & (pr > t)
            ge += ge_m.sum()
            pe += pe_m.sum()
            tp += (ge_m & pe_m).sum()
        if ge == 0:
            continue
        p = tp / pe if pe else 0.0
        r = tp / ge
        ps.append(p)
        rs.append(r)
        fs.append(2 * p * r / (p + r) if p + r > 0 else 0.0)
    return 100 * np.mean(ps), 100 * np.mean(rs), 100 * np.mean(fs)


def main():
    folder = sys.argv[1]
    pred = np.load(f"{folder}/pred.npy")
    gt = np.load(f"{folder}/gt.npy")
    mask = np.load(f"{folder}/mask.npy") > 0
    hdc = json.load(open(f"{folder}/hdc.json"))
    k = hdc["intrinsics"]
    cap = hdc["chamfer_cap"]
    vmask = gt > 0
    obj = vmask & mask
    pv = valid(pred)

    # Bias and Chamfer.
    sel = obj & pv
    bias = ((pred[sel].astype(np.float64) - gt[sel]).mean()) * 1000
    check("bias_mm", bias, hdc["bias_mm"])
    gp = points(gt, obj, k, cap)
    pp = points(pred, sel, k, cap)
    check("gt_points", len(gp), hdc["gt_points"])
    check("predicted_points", len(pp), hdc["predicted_points"])
    p2g = nearest(pp, gp).mean() * 1000
    g2p = nearest(gp, pp).mean() * 1000
    check("pred_to_gt_mm", p2g, hdc["pred_to_gt_mm"])
    check("gt_to_pred_mm", g2p, hdc["gt_to_pred_mm"])
    check("chamfer_mm", (p2g + g2p) / 2, hdc["chamfer_mm"])

    # Normals (GT normals from the GT depth, as the C++ side built them).
    ng, okg = normals(gt, k)
    npred, okp = normals(pred, k)
    scored = obj & okg & okp
    # Normal maps are stored as float32 (CV_32FC3): round as they are before the dot product.
    ng32 = ng.astype(np.float32).astype(np.float64)
    np32 = npred.astype(np.float32).astype(np.float64)
    dot = np.clip((ng32[scored] * np32[scored]).sum(-1), -1, 1)
    ang = np.degrees(np.arccos(dot))
    normal_values = ours = [ang.mean(), np.median(ang), 100 * (ang < 11.25).mean(), 100 * (ang < 22.5).mean(),
            100 * (ang < 30).mean(), float(len(ang))]
    for name, a, b in zip(["mean", "median", "11.25", "22.5", "30", "pixels"], ours,
                          hdc["normals"]):
        check(f"normals {name}", a, b, rel_tol=1e-5, abs_tol=1e-4)

    # Boundary.
    for name, a, b in zip(["precision", "recall", "f1"], boundary(pred, gt, mask, vmask),
                          hdc["boundary"]):
        check(f"boundary {name}", a, b)

    # Scale/shift on the valid GT set, then the usual object metrics.
    fs = vmask & pv
    a = np.stack([pred[fs].astype(np.float64), np.ones(fs.sum())], axis=1)
    (s, t), *_ = np.linalg.lstsq(a, gt[fs].astype(np.float64), rcond=None)
    check("scale", s, hdc["scale"], rel_tol=1e-9)
    check("shift", t, hdc["shift"], rel_tol=1e-6, abs_tol=1e-9)
    al = pred.copy()
    al[pv] = (s * pred[pv].astype(np.float64) + t).astype(np.float32)
    d = al[obj].astype(np.float64)
    d[~(np.isfinite(d) & (d > 0))] = 0  # an invalid prediction is scored as d = 0
    g = gt[obj].astype(np.float64)
    err = d - g
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.maximum(d / g, g / d)
    ratio[d == 0] = np.inf
    ours = [np.sqrt((err ** 2).mean()), (np.abs(err) / g).mean(), np.abs(err).mean()] + [
        100 * (ratio < th).mean() for th in (1.05, 1.10, 1.25)]
    for name, x, y in zip(["rmse", "rel", "mae", "d105", "d110", "d125"], ours, hdc["aligned"]):
        check(f"aligned {name}", x, y)

    if failures:
        print("\n".join(failures))
        sys.exit(1)
    print(f"OK: bias {bias:.3f} mm, chamfer {(p2g + g2p) / 2:.3f} mm, normals mean "
          f"{normal_values[0]:.3f} deg, boundary and aligned metrics match numpy")


if __name__ == "__main__":
    main()
