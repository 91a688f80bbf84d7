"""Training data: readers of the TransCG and ClearGrasp on-disk layouts and the model input
preparation of the TDCNet/HDCNet family.

Layouts and units: datasets.md. Input conventions (datasets.md, the `transcg` protocol):
RGB resized bilinearly (cv2.INTER_LINEAR) and divided by 255; raw depth, GT and mask resized with
the floor "nearest" rule (destination pixel x takes source pixel floor(x * W_src / W_dst)); depth
in metres; intrinsics scaled with the image (fx, cx by the width ratio, fy, cy by the height).

Every bad file raises DataError naming the file and what is wrong.
"""
from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

# OpenCV reads EXR only when asked to, and only if the variable is set before the import.
os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")
import cv2  # noqa: E402
import numpy as np  # noqa: E402


class DataError(ValueError):
    """A dataset file that cannot be used (the message names the file and the problem)."""


@dataclass
class Sample:
    """One frame on disk: where its files are and how to read them."""
    id: str
    rgb: str
    gt_depth: str
    mask: str
    intrinsics: Tuple[float, float, float, float, int, int]  # fx, fy, cx, cy at (width, height)
    raw_depth: Optional[str] = None  # None: synthetic ClearGrasp, input = GT with the mask deleted
    depth_units: float = 1.0         # stored units per metre (PNG depth / units); EXR is metres already
    camera: str = ""


@dataclass
class InputOptions:
    """How a frame becomes a training example (the paper size and the protocol's depth range)."""
    width: int = 320
    height: int = 240
    depth_min: float = 0.3   # input and GT depth outside [depth_min, depth_max] -> 0 ...
    depth_max: float = 1.5
    clamp_max: bool = False  # ... except that with clamp_max input depth above depth_max is clamped
                             # (the ClearGrasp evaluation's input preparation)


@dataclass
class Example:
    rgb: np.ndarray        # (3, H, W) float32 in [0, 1]
    depth: np.ndarray      # (H, W) float32 metres, 0 = hole
    gt: np.ndarray         # (H, W) float32 metres, 0 = no GT
    mask: np.ndarray       # (H, W) float32 {0, 1}, 1 = transparent/reflective object
    intrinsics: np.ndarray  # (4,) float32 fx, fy, cx, cy at (W, H)
    id: str = ""


# ---- file readers ---------------------------------------------------------------------------

def _read_json(path: str) -> dict:
    try:
        with open(path, "r", encoding="utf-8") as f:
            obj = json.load(f)
    except FileNotFoundError:
        raise DataError(f"{path}: file not found") from None
    except (OSError, ValueError) as e:
        raise DataError(f"{path}: cannot read as JSON: {e}") from None
    if not isinstance(obj, dict):
        raise DataError(f"{path}: expected a JSON object at the top level")
    return obj


def _require(obj: dict, key: str, path: str):
    if key not in obj:
        raise DataError(f"{path}: missing key '{key}'")
    return obj[key]


def read_rgb(path: str) -> np.ndarray:
    img = cv2.imread(path, cv2.IMREAD_COLOR)
    if img is None:
        raise DataError(f"{path}: cannot read as an image (missing or corrupt)")
    return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def read_depth(path: str, units: float) -> np.ndarray:
    """Depth in metres (float32): 16-bit PNG divided by units (float32 division, as the official
    loaders: np.array(Image.open(f), dtype=np.float32) / 1000), or an EXR's first channel (OpenCV's BGR
    order makes channel R the last one; the ClearGrasp EXRs hold R=G=B). NaN/Inf -> 0."""
    img = cv2.imread(path, cv2.IMREAD_ANYDEPTH | cv2.IMREAD_ANYCOLOR)
    if img is None:
        raise DataError(f"{path}: cannot read as a depth image (missing or corrupt)")
    if path.lower().endswith(".exr"):
        if img.ndim == 3:
            img = img[:, :, 2]
        d = img.astype(np.float32)
    else:
        if img.ndim != 2 or img.dtype != np.uint16:
            raise DataError(f"{path}: expected a 1-channel 16-bit depth PNG, got {img.dtype} with shape {img.shape}")
        d = img.astype(np.float32) / np.float32(units)
    d[~np.isfinite(d)] = 0
    return d


def read_mask(path: str) -> np.ndarray:
    img = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    if img is None:
        raise DataError(f"{path}: cannot read as a mask image (missing or corrupt)")
    if img.ndim == 3:
        img = img[:, :, 0]
    return img != 0


def read_npy_intrinsics(path: str) -> Tuple[float, float, float, float]:
    try:
        k = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise DataError(f"{path}: file not found") from None
    except (OSError, ValueError) as e:
        raise DataError(f"{path}: cannot read as .npy: {e}") from None
    if k.shape != (3, 3) or not np.issubdtype(k.dtype, np.floating):
        raise DataError(f"{path}: expected a 3x3 floating-point intrinsics matrix, got {k.dtype} {k.shape}")
    fx, fy, cx, cy = float(k[0, 0]), float(k[1, 1]), float(k[0, 2]), float(k[1, 2])
    if not all(math.isfinite(v) for v in (fx, fy, cx, cy)) or fx <= 0 or fy <= 0:
        raise DataError(f"{path}: invalid intrinsics fx={fx} fy={fy} cx={cx} cy={cy}")
    return fx, fy, cx, cy


# ---- layouts --------------------------------------------------------------------------------

# camera name, file index, valid-perspective list key, intrinsics file, units per metre
TRANSCG_CAMERAS = (("d435", 1, "D435_valid_perspective_list", "1-camIntrinsics-D435.npy", 1000.0),
                   ("l515", 2, "L515_valid_perspective_list", "2-camIntrinsics-L515.npy", 4000.0))
TRANSCG_INTRINSICS_SIZE = (1280, 720)  # the released matrices are in full-resolution pixels


def transcg_samples(root: str, split: str = "train", camera: str = "both") -> List[Sample]:
    """Frames of a TransCG root: metadata.json's scene list for the split (train, test or all),
    each scene's valid perspectives per camera (D435 first), the per-camera depth units."""
    meta_path = os.path.join(root, "metadata.json")
    meta = _read_json(meta_path)
    keys = ("train", "test") if split == "all" else (split,)
    if split not in ("train", "test", "all"):
        raise DataError(f"{meta_path}: unknown split '{split}' (expected train, test or all)")
    scenes: List[int] = []
    for key in keys:
        lst = _require(meta, key, meta_path)
        if not isinstance(lst, list) or not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in lst):
            raise DataError(f"{meta_path}: '{key}' must be a list of scene numbers")
        scenes.extend(s for s in lst if s not in scenes)
    cams = [c for c in TRANSCG_CAMERAS if camera in ("both", c[0])]
    if not cams:
        raise DataError(f"unknown camera '{camera}' (expected d435, l515 or both)")
    intr = {c[0]: read_npy_intrinsics(os.path.join(root, "camera_intrinsics", c[3])) for c in cams}
    out: List[Sample] = []
    for scene in scenes:
        sdir = os.path.join(root, f"scene{scene}")
        smeta_path = os.path.join(sdir, "metadata.json")
        smeta = _read_json(smeta_path)
        for name, idx, list_key, _, units in cams:
            persp = _require(smeta, list_key, smeta_path)
            if not isinstance(persp, list):
                raise DataError(f"{smeta_path}: '{list_key}' is not a list")
            for p in persp:
                p = str(p)
                if not p or re.search(r"[/\\.]", p):
                    raise DataError(f"{smeta_path}: '{list_key}' holds an invalid perspective id '{p}'")
                folder = os.path.join(sdir, p)
                fx, fy, cx, cy = intr[name]
                out.append(Sample(id=f"scene{scene}/{p}/{name}", rgb=os.path.join(folder, f"rgb{idx}.png"),
                                  raw_depth=os.path.join(folder, f"depth{idx}.png"),
                                  gt_depth=os.path.join(folder, f"depth{idx}-gt.png"),
                                  mask=os.path.join(folder, f"depth{idx}-gt-mask.png"),
                                  intrinsics=(fx, fy, cx, cy) + TRANSCG_INTRINSICS_SIZE,
                                  depth_units=units, camera=name))
    if not out:
        raise DataError(f"{meta_path}: split '{split}' has no frames")
    return out


def _frame_numbers(folder: str, suffix: str) -> List[str]:
    rx = re.compile(r"^(\d{9})" + re.escape(suffix) + "$")
    return sorted(m.group(1) for n in os.listdir(folder) for m in [rx.match(n)] if m)


def _yaml_intrinsics(path: str) -> Tuple[float, float, float, float, int, int]:
    """camera_intrinsics.yaml of a real ClearGrasp folder: flat 'key: number' lines, '#' comments."""
    try:
        with open(path, "r", encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise DataError(f"{path}: cannot read: {e}") from None
    vals: Dict[str, float] = {}
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if ":" in line:
            k, v = (s.strip() for s in line.split(":", 1))
            try:
                vals[k] = float(v)
            except ValueError:
                pass
    missing = [k for k in ("xres", "yres", "fx", "fy", "cx", "cy") if k not in vals]
    if missing:
        raise DataError(f"{path}: missing numeric keys {', '.join(missing)}")
    return vals["fx"], vals["fy"], vals["cx"], vals["cy"], int(vals["xres"]), int(vals["yres"])


def _fov_intrinsics(path: str) -> Tuple[float, float, float, float, int, int]:
    j = _read_json(path)
    try:
        fov = j["camera"]["field_of_view"]
        ax, ay = float(fov["x_axis_rads"]), float(fov["y_axis_rads"])
        w, h = int(j["image"]["width_px"]), int(j["image"]["height_px"])
    except (KeyError, TypeError, ValueError):
        raise DataError(f"{path}: expected camera.field_of_view.{{x,y}}_axis_rads and image.{{width,height}}_px") from None
    if not (0 < ax < math.pi and 0 < ay < math.pi) or w <= 0 or h <= 0:
        raise DataError(f"{path}: invalid field of view or image size")
    return (w / 2) / math.tan(ax / 2), (h / 2) / math.tan(ay / 2), w / 2, h / 2, w, h


def cleargrasp_samples(root: str, split: str = "train") -> List[Sample]:
    """Frames of ClearGrasp folders under root (searched recursively, sorted): synthetic folders
    (with rgb-imgs/) and real camera folders (with camera_intrinsics.yaml). split: 'train' = the
    synthetic '<object>-train' folders (cleargrasp-dataset-train), 'all' = every folder found,
    anything else = folders whose path relative to root starts with it (e.g. synthetic-val,
    real-val/d435)."""
    if not os.path.isdir(root):
        raise DataError(f"{root}: not a folder")
    synthetic, real = [], []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames.sort()
        if os.path.isdir(os.path.join(dirpath, "rgb-imgs")):
            synthetic.append(dirpath)
            dirnames[:] = []
        elif "camera_intrinsics.yaml" in filenames:
            real.append(dirpath)

    def chosen(d: str) -> bool:
        rel = os.path.relpath(d, root).replace(os.sep, "/")
        if split == "all":
            return True
        if split == "train":
            return os.path.basename(d).endswith("-train")
        return rel == split or rel.startswith(split.rstrip("/") + "/") or (rel == "." and split in ("", "."))

    out: List[Sample] = []
    for d in synthetic:
        if not chosen(d):
            continue
        rel = os.path.relpath(d, root).replace(os.sep, "/")
        for n in _frame_numbers(os.path.join(d, "rgb-imgs"), "-rgb.jpg"):
            out.append(Sample(id=f"{rel}/{n}", rgb=os.path.join(d, "rgb-imgs", f"{n}-rgb.jpg"),
                              gt_depth=os.path.join(d, "depth-imgs-rectified", f"{n}-depth-rectified.exr"),
                              mask=os.path.join(d, "segmentation-masks", f"{n}-segmentation-mask.png"),
                              intrinsics=_fov_intrinsics(os.path.join(d, "json-files", f"{n}-masks.json")),
                              camera="synthetic"))
    for d in real:
        if not chosen(d):
            continue
        rel = os.path.relpath(d, root).replace(os.sep, "/")
        k = _yaml_intrinsics(os.path.join(d, "camera_intrinsics.yaml"))
        for n in _frame_numbers(d, "-transparent-rgb-img.jpg"):
            out.append(Sample(id=f"{rel}/{n}", rgb=os.path.join(d, f"{n}-transparent-rgb-img.jpg"),
                              raw_depth=os.path.join(d, f"{n}-transparent-depth-img.exr"),
                              gt_depth=os.path.join(d, f"{n}-opaque-depth-img.exr"),
                              mask=os.path.join(d, f"{n}-mask.png"), intrinsics=k,
                              camera=os.path.basename(d)))
    if not out:
        raise DataError(f"{root}: no ClearGrasp frames for split '{split}' (synthetic folders with rgb-imgs/, "
                        "real folders with camera_intrinsics.yaml)")
    return out


def dataset_samples(layout: str, root: str, split: str = "train", camera: str = "both") -> List[Sample]:
    if layout == "transcg":
        return transcg_samples(root, split, camera)
    if layout == "cleargrasp":
        return cleargrasp_samples(root, split)
    raise DataError(f"unknown dataset layout '{layout}' (expected transcg or cleargrasp)")


# ---- input preparation ----------------------------------------------------------------------

def resize_nearest(img: np.ndarray, width: int, height: int) -> np.ndarray:
    """The floor nearest rule of protocols.md, in exact integer arithmetic."""
    h, w = img.shape[:2]
    ys = (np.arange(height, dtype=np.int64) * h) // height
    xs = (np.arange(width, dtype=np.int64) * w) // width
    return img[ys[:, None], xs[None, :]]


def prepare(sample: Sample, opts: InputOptions) -> Example:
    rgb = read_rgb(sample.rgb)
    gt = read_depth(sample.gt_depth, sample.depth_units)
    mask = read_mask(sample.mask)
    if sample.raw_depth is None:
        raw = np.where(mask, 0, gt).astype(np.float32)  # synthetic ClearGrasp: delete the objects
    else:
        raw = read_depth(sample.raw_depth, sample.depth_units)
    shapes = {sample.rgb: rgb.shape[:2], sample.gt_depth: gt.shape, sample.mask: mask.shape,
              sample.raw_depth or "input": raw.shape}
    if len(set(shapes.values())) != 1:
        raise DataError(f"{sample.id}: image sizes differ: " + ", ".join(f"{k} {v[1]}x{v[0]}" for k, v in shapes.items()))
    h, w = gt.shape
    W, H = opts.width, opts.height
    rgb = cv2.resize(rgb, (W, H), interpolation=cv2.INTER_LINEAR).astype(np.float32) / 255.0
    raw, gt, mask = (resize_nearest(a, W, H) for a in (raw, gt, mask))
    gt = np.where((gt < opts.depth_min) | (gt > opts.depth_max), 0, gt)
    if opts.clamp_max:
        raw = np.where(raw < opts.depth_min, 0, np.minimum(raw, opts.depth_max))
    else:
        raw = np.where((raw < opts.depth_min) | (raw > opts.depth_max), 0, raw)
    fx, fy, cx, cy, kw, kh = sample.intrinsics
    k = np.array([fx * W / kw, fy * H / kh, cx * W / kw, cy * H / kh], dtype=np.float32)
    return Example(rgb=np.ascontiguousarray(rgb.transpose(2, 0, 1)), depth=raw.astype(np.float32),
                   gt=gt.astype(np.float32), mask=mask.astype(np.float32), intrinsics=k, id=sample.id)


@dataclass
class FrameCache:
    """Prepared examples kept in memory when the dataset is small enough (decoding dominates
    otherwise for tiny models); None entries are loaded on demand."""
    samples: List[Sample]
    opts: InputOptions
    max_cached: int = 0
    _cache: Dict[int, Example] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, i: int) -> Example:
        ex = self._cache.get(i)
        if ex is None:
            ex = prepare(self.samples[i], self.opts)
            if len(self._cache) < self.max_cached:
                self._cache[i] = ex
        return ex


def collate(examples: List[Example]):
    import torch
    return (torch.from_numpy(np.stack([e.rgb for e in examples])),
            torch.from_numpy(np.stack([e.depth for e in examples])),
            torch.from_numpy(np.stack([e.gt for e in examples])),
            torch.from_numpy(np.stack([e.mask for e in examples])),
            torch.from_numpy(np.stack([e.intrinsics for e in examples])))
