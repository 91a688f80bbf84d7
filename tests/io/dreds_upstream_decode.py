"""Decodes DREDS / STD frames as the upstream loader does, for the io cross-check test.

Re-implements (not copies) the rules of PKU-EPIC/DREDS SwinDRNet/datasets/datasets.py:
- SwinDRNetDataset.__getitem__: depth with cv2.imread(IMREAD_ANYCOLOR | IMREAD_ANYDEPTH), the
  first channel when there are three; mask.exr through exr_loader(ndim=1) (channel R as float32)
  then np.array(mask * 255, dtype=np.int32); mask.png through PIL; the material mask from the
  meta table, object region = materials 2 (transparent) and 3 (specular);
- load_meta: a line split on " " with more than 5 words has its material in word 5, a shorter
  one in word 2.
NaN/Inf and negative depth become 0 (the scoring rule: valid = GT > 0 after NaN/Inf -> 0).

Usage: dreds_upstream_decode.py OUT_PREFIX RAW GT MASK META [OUT_PREFIX RAW GT MASK META ...].
Writes OUT_PREFIX.{raw,gt}.f32, .ids.i32 and .region.u8 (raw bytes, row-major) and prints one
JSON line per frame: raw_non_finite, gt_non_finite, rows, cols.
"""
import json
import os
import sys

os.environ["OPENCV_IO_ENABLE_OPENEXR"] = "1"
import cv2  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402


def depth(path):
    image = cv2.imread(path, cv2.IMREAD_ANYCOLOR | cv2.IMREAD_ANYDEPTH)
    if image.ndim == 3:
        image = image[:, :, 0]
    image = np.array(image, dtype=np.float32)
    bad = ~np.isfinite(image)
    image[bad] = 0.0
    image[image < 0] = 0.0
    return image, int(bad.sum())


def instance_ids(path):
    if path.endswith(".exr"):
        # exr_loader(ndim=1) reads channel R as float32; OpenCV gives B, G, R.
        channel_r = cv2.imread(path, cv2.IMREAD_UNCHANGED)[:, :, 2].astype(np.float32)
        return np.array(channel_r * 255, dtype=np.int32)
    return np.array(Image.open(path)).astype(np.int32)


def meta_materials(path):
    table = []
    with open(path, "r") as f:
        for line in f.readlines():
            words = line.split(" ")
            material = int(words[5]) if len(words) > 5 else int(words[2])
            table.append((int(words[0]), material))
    return table


def region(ids, table):
    material = np.full(ids.shape, -1)
    for index, m in table:
        material[ids == index] = m
    return np.where((material == 2) | (material == 3), 255, 0).astype(np.uint8)


args = sys.argv[1:]
for k in range(0, len(args), 5):
    out, raw_path, gt_path, mask_path, meta_path = args[k:k + 5]
    raw, raw_bad = depth(raw_path)
    gt, gt_bad = depth(gt_path)
    ids = instance_ids(mask_path)
    raw.tofile(out + ".raw.f32")
    gt.tofile(out + ".gt.f32")
    ids.tofile(out + ".ids.i32")
    region(ids, meta_materials(meta_path)).tofile(out + ".region.u8")
    print(json.dumps({"raw_non_finite": raw_bad, "gt_non_finite": gt_bad,
                      "rows": int(gt.shape[0]), "cols": int(gt.shape[1])}))
