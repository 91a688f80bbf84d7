"""What the numpy re-implementations of upstream scoring (upstream_presets_reference.py,
dreds_code_reference.py) share: the metric keys, the delta thresholds, the nearest rule and the
collected mismatches."""
import math

import numpy as np

KEYS = ["rmse", "rel", "mae", "d105", "d110", "d125"]
THRESHOLDS = [1.05, 1.10, 1.25]
failures = []


def fail(msg):
    failures.append(msg)


def close(a, b, rel=1e-6, abs_tol=1e-9):
    return math.isclose(a, b, rel_tol=rel, abs_tol=abs_tol)


def nearest(a, w, h):
    """cv2.INTER_NEAREST / torch 'nearest': dst (x, y) <- src (floor(x W/w), floor(y H/h))."""
    ys = (np.arange(h) * a.shape[0]) // h
    xs = (np.arange(w) * a.shape[1]) // w
    return a[ys][:, xs]
