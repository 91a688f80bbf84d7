"""Independent decoding of depth/mask files with OpenCV, for the io cross-check tests.

Usage: depth_stats.py SCALE FILE [SCALE FILE ...]. SCALE multiplies integer (PNG) values; EXR
values are metres (channel R). Prints one JSON object per file: valid (finite and > 0),
non_finite, min, max (metres over valid pixels), nonzero (for masks: SCALE "mask").
"""
import json
import os
import sys

os.environ["OPENCV_IO_ENABLE_OPENEXR"] = "1"
import cv2  # noqa: E402
import numpy as np  # noqa: E402

args = sys.argv[1:]
for scale, path in zip(args[0::2], args[1::2]):
    image = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if image is None:
        print(json.dumps({"file": path, "error": "unreadable"}))
        continue
    if scale == "mask":
        channel = image if image.ndim == 2 else image[..., 0]
        print(json.dumps({"file": path, "nonzero": int((channel != 0).sum())}))
        continue
    if image.ndim == 3:
        image = image[..., 2]  # OpenCV returns B, G, R: R is the last channel
    if image.dtype == np.uint16:
        depth = image.astype(np.float64) * float(scale)
    else:
        depth = image.astype(np.float64)
    finite = np.isfinite(depth)
    valid = finite & (depth > 0)
    print(json.dumps({
        "file": path,
        "valid": int(valid.sum()),
        "non_finite": int((~finite).sum()),
        "min": float(depth[valid].min()) if valid.any() else None,
        "max": float(depth[valid].max()) if valid.any() else None,
    }))
