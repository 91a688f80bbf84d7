"""The module's readers against `hdc-eval info` and against independent reads of the same files
(PIL as the official TransCG loader reads them, OpenCV), bit for bit."""
import json
import os
import shutil
import struct
import zlib

import cv2
import numpy as np
import pytest
from PIL import Image

import hdc_eval
from conftest import info_json

UNITS = {"d435": 1000, "l515": 4000}


def bits(a):
    """Float arrays as their bit patterns: equality without NaN/-0 subtleties."""
    return np.ascontiguousarray(a, dtype=np.float32).view(np.uint32)


def check_against_info(ds, info):
    assert [f["id"] for f in info["frames"]] == ds.ids()
    assert len(ds) == len(info["frames"])
    for frame, facts in zip(ds, info["frames"]):
        assert frame.id == facts["id"]
        assert (frame.camera, frame.scene_type) == (facts["camera"], facts["scene_type"])
        assert (frame.width, frame.height) == (facts["width"], facts["height"])
        k = frame.intrinsics
        assert (k[0, 0], k[1, 1], k[0, 2], k[1, 2]) == (facts["fx"], facts["fy"], facts["cx"], facts["cy"])
        for arr, prefix in ((frame.depth, "raw"), (frame.gt, "gt")):
            valid = arr[np.isfinite(arr) & (arr > 0)]
            assert valid.size == facts[f"{prefix}_valid"]
            if valid.size:
                assert float(valid.min()) == facts[f"{prefix}_min"]
                assert float(valid.max()) == facts[f"{prefix}_max"]
        assert frame.depth_non_finite == facts["raw_nan"]
        assert frame.gt_non_finite == facts["gt_nan"]
        assert int(np.count_nonzero(frame.mask)) == facts["mask_pixels"]


def test_transcg_matches_info(transcg_root):
    ds = hdc_eval.TransCG(transcg_root, split="all")
    check_against_info(ds, info_json("--dataset", "transcg", "--root", transcg_root, "--split", "all"))
    d435 = hdc_eval.TransCG(transcg_root, split="test", camera="d435")
    assert d435.ids() == [f["id"] for f in info_json("--dataset", "transcg", "--root", transcg_root,
                                                      "--split", "test", "--camera", "d435")["frames"]]


def test_cleargrasp_matches_info(cleargrasp_root):
    ds = hdc_eval.ClearGrasp(cleargrasp_root)
    check_against_info(ds, info_json("--dataset", "cleargrasp", "--root", cleargrasp_root))
    sub = hdc_eval.ClearGrasp(cleargrasp_root, subset="real-val/d435")
    assert all(i.startswith("real-val/d435/") for i in sub.ids()) and len(sub) > 0


def test_cleargrasp_sample_matches_info(cleargrasp_sample):
    ds = hdc_eval.ClearGrasp(cleargrasp_sample)
    check_against_info(ds, info_json("--dataset", "cleargrasp", "--root", cleargrasp_sample))


def test_transcg_pixels_are_the_official_loaders(transcg_root):
    ds = hdc_eval.TransCG(transcg_root, split="all")
    for frame in ds:
        src = frame.sources
        units = UNITS[frame.camera]
        # TransCG's loader: np.array(Image.open(f), dtype=np.float32) / scale.
        for arr, path in ((frame.depth, src["depth"]), (frame.gt, src["gt"])):
            official = np.array(Image.open(path), dtype=np.float32) / units
            assert arr.dtype == np.float32 and arr.shape == official.shape
            assert np.array_equal(bits(arr), bits(official)), path
            assert np.array_equal(bits(arr), bits(cv2.imread(path, cv2.IMREAD_UNCHANGED).astype(np.float32) / units))
        mask = cv2.imread(src["mask"], cv2.IMREAD_UNCHANGED)
        assert np.array_equal(frame.mask, np.where(mask > 0, 255, 0).astype(np.uint8))
        rgb = cv2.cvtColor(cv2.imread(src["rgb"], cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)
        assert frame.rgb.dtype == np.uint8 and np.array_equal(frame.rgb, rgb)


def exr_depth(path):
    img = cv2.imread(path, cv2.IMREAD_UNCHANGED)
    assert img is not None, path
    d = (img[:, :, 2] if img.ndim == 3 else img).astype(np.float32)
    d[~np.isfinite(d)] = 0
    d[d < 0] = 0
    return d


def check_cleargrasp_pixels(ds):
    for frame in ds:
        src = frame.sources
        assert np.array_equal(bits(frame.gt), bits(exr_depth(src["gt"]))), src["gt"]
        if src["depth"]:
            assert np.array_equal(bits(frame.depth), bits(exr_depth(src["depth"]))), src["depth"]
        mask = cv2.imread(src["mask"], cv2.IMREAD_UNCHANGED)
        mask = mask[:, :, 0] if mask.ndim == 3 else mask
        assert np.array_equal(frame.mask, np.where(mask > 0, 255, 0).astype(np.uint8))


def test_cleargrasp_pixels_are_the_stored_float32(cleargrasp_root):
    check_cleargrasp_pixels(hdc_eval.ClearGrasp(cleargrasp_root))


def test_cleargrasp_sample_pixels(cleargrasp_sample):
    check_cleargrasp_pixels(hdc_eval.ClearGrasp(cleargrasp_sample, subset="real-val/d435"))


def png16(values, interlaced=False):
    """A 16-bit grey PNG (filter 0), optionally Adam7-interlaced (which the fast decoder leaves to
    OpenImageIO)."""
    h, w = values.shape
    raw = b""
    if not interlaced:
        for row in values.astype(">u2"):
            raw += b"\0" + row.tobytes()
    else:
        passes = ((0, 0, 8, 8), (4, 0, 8, 8), (0, 4, 4, 8), (2, 0, 4, 4), (0, 2, 2, 4), (1, 0, 2, 2), (0, 1, 1, 2))
        for x0, y0, dx, dy in passes:
            sub = values[y0::dy, x0::dx]
            if sub.size:
                for row in sub.astype(">u2"):
                    raw += b"\0" + row.tobytes()

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    ihdr = struct.pack(">IIBBBBB", w, h, 16, 0, 0, 0, 1 if interlaced else 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b"")


@pytest.mark.parametrize("interlaced", [False, True], ids=["fast-decoder", "openimageio"])
def test_every_uint16_value_divides_like_numpy(tmp_path, interlaced):
    """All 65536 values for both cameras (D435 / 1000, L515 / 4000) through the reader equal
    numpy's float32 division, bit for bit."""
    from conftest import run_cli
    root = tmp_path / "t"
    run_cli("synth", "--layout", "transcg", "--out", root, "--seed", 1, "--scenes", 1,
            "--perspectives", 1, "--width", 256, "--height", 256)
    values = np.arange(65536, dtype=np.uint16).reshape(256, 256)
    data = png16(values, interlaced)
    for name in ("depth1.png", "depth1-gt.png", "depth2.png", "depth2-gt.png"):
        (root / "scene1" / "0" / name).write_bytes(data)
    # Our encoder against PIL: the file holds exactly these values.
    assert np.array_equal(np.array(Image.open(root / "scene1" / "0" / "depth1.png")), values)
    ds = hdc_eval.TransCG(str(root), split="all", parts=("depth", "gt", "mask"))
    seen = set()
    for frame in ds:
        expected = values.astype(np.float32) / np.float32(UNITS[frame.camera])
        assert np.array_equal(bits(frame.depth), bits(expected)), frame.id
        assert np.array_equal(bits(frame.gt), bits(expected)), frame.id
        # The reciprocal multiplication really differs (the test can tell the two apart).
        assert not np.array_equal(bits(values.astype(np.float32) * np.float32(1 / UNITS[frame.camera])), bits(expected))
        seen.add(frame.camera)
    assert seen == {"d435", "l515"}


def test_parts_skip_rgb(transcg_root):
    full = hdc_eval.TransCG(transcg_root, split="all")
    lean = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    a, b = full[0], lean[0]
    assert a.rgb is not None and b.rgb is None
    assert np.array_equal(bits(a.depth), bits(b.depth)) and (a.width, a.height) == (b.width, b.height)
    with pytest.raises(ValueError, match="unknown part"):
        hdc_eval.TransCG(transcg_root, parts=("normals",))


def test_indexing_and_iteration_agree(transcg_root):
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    ids = [f.id for f in ds]
    assert ids == ds.ids() == [ds[i].id for i in range(len(ds))]
    assert ds[-1].id == ids[-1] and ds.load(ids[1]).id == ids[1]
    assert [f.id for f in ds.frames(ahead=4)] == ids
    with pytest.raises(IndexError):
        ds[len(ds)]
    with pytest.raises(KeyError):
        ds.load("scene99/0/d435")
    assert ds.record(0)["id"] == ids[0]


def test_transcg_frames_carry_their_scene_objects(transcg_root):
    """frame.objects and record()["objects"]: the scene's model_list (the per-object breakdown's
    groups), also after pickling."""
    import pickle
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    for i, frame in enumerate(ds):
        scene = frame.id.split("/")[0]
        with open(os.path.join(transcg_root, scene, "metadata.json")) as f:
            expected = [str(o) for o in json.load(f)["model_list"]]
        assert frame.objects == expected, frame.id
        assert ds.record(i)["objects"] == expected
        assert pickle.loads(pickle.dumps(frame)).objects == expected
