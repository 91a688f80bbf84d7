"""Tests of the reference trainer (tools/train.py, tools/hdc_training): loss, data readers,
a tiny training run whose checkpoint the converter accepts, and exact resumption.

Run: /usr/bin/python3 -m unittest discover -s tools/tests -v   (CTest: tools_python_reference)
HDC_EVAL_EXE (set by tests/tools/CMakeLists.txt) points at the hdc-eval binary for the tests that
read `hdc-eval synth` output; they skip where it is unset.
"""
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest
import argparse

import cv2
import h5py
import numpy as np
import torch

TOOLS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, TOOLS)

from hdc_models.checkpoint import CheckpointError, load_checkpoint_dict  # noqa: E402
from hdc_models.config import HDCNetConfig  # noqa: E402
from hdc_models.hdcnet import HDCNet  # noqa: E402
from hdc_models.weights_io import load_model  # noqa: E402
from hdc_training import data as tdata  # noqa: E402
from hdc_training.loss import back_project, normal_loss, normals, shrink_cross, training_loss  # noqa: E402
from hdc_training.trainer import build_config, initialise  # noqa: E402

TRAIN = os.path.join(TOOLS, "train.py")
CONVERTER = os.path.join(TOOLS, "convert_checkpoint.py")
torch.set_num_threads(1)

# A tiny model (fast enough for a unit test at 64x64) with a non-default btmfm_heads, which the
# tensor shapes do not determine: the converter must take it from the checkpoint's config.
TINY = ["--embed-dim", "8", "--depths", "1,1,1,1", "--num-heads", "1,1,2,2", "--resnet-blocks", "1,1,1,1",
        "--decoder-width", "8", "--head-width", "4", "--btmfm-heads", "4", "--width", "64", "--height", "64",
        "--threads", "1"]


def run(*args):
    return subprocess.run([sys.executable, *args], capture_output=True, text=True,
                          env=dict(os.environ, OMP_NUM_THREADS="1"))


def plane_depth(h, w, k, normal, offset):
    """Planar depth of the plane n . X = offset seen through intrinsics k = (fx, fy, cx, cy)."""
    fx, fy, cx, cy = k
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    ray = np.stack([(u - cx) / fx, (v - cy) / fy, np.ones_like(u)])
    return (offset / np.tensordot(np.asarray(normal, dtype=np.float64), ray, axes=1)).astype(np.float32)


def write_transcg(root, scenes=2, perspectives=2, size=(128, 96), seed=0):
    """A TransCG-layout dataset (both metadata levels, .npy intrinsics at 1280x720, D435 depth in
    mm, L515 in quarter mm, masks {0,255} and {0,1}): a tilted table with a box, the box pixels
    missing from the raw depth."""
    rng = np.random.default_rng(seed)
    w, h = size
    os.makedirs(os.path.join(root, "camera_intrinsics"))
    np.save(os.path.join(root, "camera_intrinsics", "1-camIntrinsics-D435.npy"),
            np.array([[927.17, 0, 651.32], [0, 927.37, 349.62], [0, 0, 1]]))
    np.save(os.path.join(root, "camera_intrinsics", "2-camIntrinsics-L515.npy"),
            np.array([[902.403, 0, 650.961], [0, 902.803, 365.441], [0, 0, 1]]))
    train = list(range(1, scenes + 1))
    with open(os.path.join(root, "metadata.json"), "w") as f:
        json.dump({"total_scenes": scenes + 1, "perspective_num": perspectives, "train": train,
                   "test": [scenes + 1]}, f)
    for s in range(1, scenes + 2):
        sdir = os.path.join(root, f"scene{s}")
        os.makedirs(sdir)
        persp = list(range(perspectives))
        with open(os.path.join(sdir, "metadata.json"), "w") as f:
            json.dump({"type": "cluttered", "split": "train" if s in train else "test",
                       "D435_valid_perspective_list": persp, "L515_valid_perspective_list": persp[1:],
                       "model_list": [1]}, f)
        for p in persp:
            pdir = os.path.join(sdir, str(p))
            os.makedirs(pdir)
            for cam, units, mask_value in ((1, 1000, 255), (2, 4000, 1)):
                k = (927.0 * w / 1280, 927.0 * h / 720, w / 2, h / 2)
                n = np.array([0.0, -math.sin(0.5 + 0.1 * p), -math.cos(0.5 + 0.1 * p)])
                gt = plane_depth(h, w, k, n, -0.8 - 0.05 * s)
                mask = np.zeros((h, w), bool)
                y0, x0 = rng.integers(10, h // 2), rng.integers(10, w // 2)
                mask[y0:y0 + h // 3, x0:x0 + w // 3] = True
                gt[mask] -= 0.06
                raw = np.where(mask & (rng.random((h, w)) < 0.7), 0, gt)
                rgb = np.dstack([(gt * 200) % 255, np.where(mask, 220, 60), np.full((h, w), 90)]).astype(np.uint8)
                cv2.imwrite(os.path.join(pdir, f"rgb{cam}.png"), rgb[:, :, ::-1])
                cv2.imwrite(os.path.join(pdir, f"depth{cam}.png"), np.round(raw * units).astype(np.uint16))
                cv2.imwrite(os.path.join(pdir, f"depth{cam}-gt.png"), np.round(gt * units).astype(np.uint16))
                cv2.imwrite(os.path.join(pdir, f"depth{cam}-gt-mask.png"), mask.astype(np.uint8) * mask_value)
    return root


class NormalLoss(unittest.TestCase):
    K = (300.0, 310.0, 40.0, 30.0)

    def test_plane_normal_is_the_true_normal(self):
        n = np.array([0.2, -0.5, -0.84])
        n /= np.linalg.norm(n)
        z = torch.from_numpy(plane_depth(60, 80, self.K, n, -0.7))[None]
        k = torch.tensor([self.K])
        got = normals(z, k)[0, :, :-1, :-1].reshape(3, -1).double()
        got = got / got.norm(dim=0, keepdim=True)
        cos = (got * torch.from_numpy(n)[:, None]).sum(0).abs()
        self.assertGreater(float(cos.min()), 1 - 1e-5)

    def test_loss_zero_for_same_orientation_positive_for_tilt(self):
        n = np.array([0.0, -0.4, -0.9165])
        k = torch.tensor([self.K])
        gt = torch.from_numpy(plane_depth(60, 80, self.K, n, -0.7))[None]
        parallel = torch.from_numpy(plane_depth(60, 80, self.K, n, -0.75))[None]  # same normal, farther
        tilted = torch.from_numpy(plane_depth(60, 80, self.K, [0.3, -0.4, -0.866], -0.7))[None]
        m = torch.ones(1, 60, 80, dtype=torch.bool)
        self.assertLess(float(normal_loss(parallel, gt, m, k)), 1e-5)
        self.assertGreater(float(normal_loss(tilted, gt, m, k)), 0.02)

    def test_shrunk_mask_avoids_invalid_neighbours(self):
        m = torch.zeros(1, 6, 7, dtype=torch.bool)
        m[0, 1:5, 1:6] = True
        mp = shrink_cross(m)
        self.assertEqual(int(mp.sum()), 2 * 3)
        self.assertTrue(bool(mp[0, 2:4, 2:5].all()))
        # A depth spike outside M' does not reach the loss: pred differs from GT only at an
        # M pixel whose neighbours are outside M.
        gt = torch.full((1, 6, 7), 0.8)
        pred = gt.clone()
        pred[0, 1, 1] = 5.0
        self.assertEqual(float(normal_loss(pred, gt, m, torch.tensor([[5.0, 5.0, 3.0, 3.0]]))), 0.0)

    def test_back_projection(self):
        p = back_project(torch.full((1, 2, 3), 2.0), torch.tensor([[100.0, 50.0, 1.0, 0.5]]))
        self.assertAlmostEqual(float(p[0, 0, 1, 2]), (2 - 1.0) * 2 / 100)
        self.assertAlmostEqual(float(p[0, 1, 1, 2]), (1 - 0.5) * 2 / 50)

    def test_masked_mse_ignores_pixels_outside_m(self):
        gt = torch.full((1, 4, 4), 1.0)
        gt[0, 0, 0] = 0.0  # no GT
        mask = torch.ones(1, 4, 4)
        mask[0, 3, 3] = 0  # not an object
        pred = gt + 0.1
        pred[0, 0, 0] = 9.0
        pred[0, 3, 3] = 9.0
        out = training_loss(pred, gt, mask, torch.tensor([[4.0, 4.0, 2.0, 2.0]]), 0.0)
        self.assertAlmostEqual(float(out["mse"]), 0.01, places=6)


class LossDecreases(unittest.TestCase):
    def test_fixed_batch(self):
        torch.manual_seed(0)
        cfg = build_config("hdcnet", True, True, embed_dim=8, depths=[1, 1, 1, 1], num_heads=[1, 1, 2, 2],
                           resnet_blocks=[1, 1, 1, 1], decoder_width=8, head_width=4)
        model = initialise(HDCNet(cfg)).train()
        opt = torch.optim.AdamW(model.parameters(), lr=1e-3)
        k = torch.tensor([[60.0, 60.0, 32.0, 32.0]] * 2)
        gt = torch.from_numpy(np.stack([plane_depth(64, 64, k[0].tolist(), [0, -0.5, -0.866], -0.8)] * 2))
        rgb = torch.rand(2, 3, 64, 64)
        mask = torch.zeros(2, 64, 64)
        mask[:, 10:40, 20:50] = 1
        depth = gt * (1 - mask)
        losses = []
        for _ in range(6):
            loss = training_loss(model(rgb, depth), gt, mask, k, 0.005)["loss"]
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(float(loss))
        self.assertLess(losses[-1], 0.9 * losses[0], losses)
        self.assertTrue(all(b < a for a, b in zip(losses, losses[1:])), losses)


class Readers(unittest.TestCase):
    def test_transcg_layout(self):
        with tempfile.TemporaryDirectory() as tmp:
            root = write_transcg(os.path.join(tmp, "d"), scenes=2, perspectives=2)
            train = tdata.transcg_samples(root, "train")
            self.assertEqual([s.id for s in train],
                             ["scene1/0/d435", "scene1/1/d435", "scene1/1/l515",
                              "scene2/0/d435", "scene2/1/d435", "scene2/1/l515"])
            self.assertEqual(len(tdata.transcg_samples(root, "all")), 9)
            ex = tdata.prepare(train[2], tdata.InputOptions(width=64, height=48))
            self.assertEqual(ex.rgb.shape, (3, 48, 64))
            self.assertLessEqual(float(ex.rgb.max()), 1.0)
            # L515: quarter millimetres -> metres; mask stored as {0,1}.
            stored = cv2.imread(train[2].gt_depth, cv2.IMREAD_UNCHANGED)
            self.assertAlmostEqual(float(ex.gt[0, 0]), stored[0, 0] / 4000.0, places=6)
            self.assertGreater(float(ex.mask.sum()), 0)
            np.testing.assert_allclose(ex.intrinsics, [902.403 * 64 / 1280, 902.803 * 48 / 720,
                                                       650.961 * 64 / 1280, 365.441 * 48 / 720], rtol=1e-6)
            os.remove(os.path.join(root, "scene2", "1", "depth2-gt.png"))
            with self.assertRaisesRegex(tdata.DataError, "depth2-gt.png"):
                tdata.prepare(tdata.transcg_samples(root, "train")[5], tdata.InputOptions())
            with open(os.path.join(root, "scene1", "metadata.json"), "w") as f:
                f.write("{}")
            with self.assertRaisesRegex(tdata.DataError, "scene1.*D435_valid_perspective_list"):
                tdata.transcg_samples(root, "train")

    def test_nearest_rule(self):
        src = np.arange(10)[None, :].repeat(2, 0)
        np.testing.assert_array_equal(tdata.resize_nearest(src, 4, 1)[0], [0, 2, 5, 7])

    def test_cleargrasp_layout_from_synth(self):
        exe = os.environ.get("HDC_EVAL_EXE")
        if not exe or not os.path.exists(exe):
            self.skipTest("HDC_EVAL_EXE (the hdc-eval binary) not set")
        with tempfile.TemporaryDirectory() as tmp:
            root = os.path.join(tmp, "cg")
            r = subprocess.run([exe, "synth", "--layout", "cleargrasp", "--out", root, "--width", "128",
                                "--height", "72", "--perspectives", "1"], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            every = tdata.cleargrasp_samples(root, "all")
            real = tdata.cleargrasp_samples(root, "real-val/d435")
            synthetic = tdata.cleargrasp_samples(root, "synthetic-val")
            self.assertTrue(real and synthetic)
            self.assertEqual(len(every), len(tdata.cleargrasp_samples(root, "real-test")) + len(real)
                             + len(synthetic) + len(tdata.cleargrasp_samples(root, "synthetic-test")))
            opts = tdata.InputOptions(width=64, height=48, depth_min=0.1, clamp_max=True)
            for s in (real[0], synthetic[0]):
                ex = tdata.prepare(s, opts)
                self.assertTrue(np.isfinite(ex.gt).all())
                self.assertGreater(float((ex.gt > 0).mean()), 0.3, s.id)
                self.assertGreater(float(ex.mask.sum()), 0, s.id)
            ex = tdata.prepare(synthetic[0], opts)
            self.assertEqual(float(ex.depth[ex.mask > 0].max()), 0.0, "synthetic input = GT with objects deleted")


class TrainingRuns(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.root = write_transcg(os.path.join(cls.tmp.name, "data"), scenes=2, perspectives=2)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def train(self, out, *extra):
        r = run(TRAIN, "--dataset", "transcg", "--root", self.root, "--out", out, *TINY, *extra)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        return r.stdout

    def test_tiny_run_converts(self):
        out = os.path.join(self.tmp.name, "run1")
        log = self.train(out, "--max-steps", "2", "--batch-size", "2", "--log-every", "1")
        self.assertIn("step 2/", log)
        ckpt = load_checkpoint_dict(os.path.join(out, "last.pth"))
        for key in ("model_state_dict", "optimizer_state_dict", "epoch", "config", "args"):
            self.assertIn(key, ckpt)
        self.assertEqual((ckpt["epoch"], ckpt["step"], ckpt["epoch_step"]), (0, 2, 2))
        h5 = os.path.join(out, "w.h5")
        r = run(CONVERTER, "--checkpoint", os.path.join(out, "last.pth"), "--out", h5, "--compress")
        self.assertEqual(r.returncode, 0, r.stderr)
        with h5py.File(h5, "r") as f:
            self.assertEqual(f.attrs["arch"], "hdcnet")
            cfg = json.loads(f.attrs["config_json"])
        self.assertEqual((cfg["embed_dim"], cfg["decoder_width"], cfg["btmfm_heads"]), (8, 8, 4))
        self.assertEqual((cfg["train_width"], cfg["train_height"]), (64, 64))
        self.assertIn("tools/train.py", cfg["provenance"])
        model, _ = load_model(h5)
        ref = HDCNet(HDCNetConfig.from_dict(ckpt["config"]))
        ref.load_state_dict(ckpt["model_state_dict"])
        x, d = torch.rand(1, 3, 64, 64), torch.rand(1, 64, 64) + 0.5
        with torch.no_grad():
            self.assertTrue(torch.equal(model(x, d), ref.eval()(x, d)))
        r = run(CONVERTER, "--checkpoint", os.path.join(out, "last.pth"), "--out", h5, "--btmfm-heads", "8")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("btmfm-heads", r.stderr)

    def test_resume_continues_exactly(self):
        straight = os.path.join(self.tmp.name, "straight")
        self.train(straight, "--epochs", "2", "--batch-size", "3", "--no-btmfm")
        parts = os.path.join(self.tmp.name, "parts")
        self.train(parts, "--epochs", "2", "--batch-size", "3", "--no-btmfm", "--max-steps", "3")
        first = load_checkpoint_dict(os.path.join(parts, "last.pth"))
        self.assertEqual((first["epoch"], first["epoch_step"], first["step"]), (1, 1, 3))
        log = self.train(parts, "--epochs", "2", "--batch-size", "3", "--no-btmfm", "--resume")
        self.assertIn("resumed from", log)
        a = load_checkpoint_dict(os.path.join(straight, "last.pth"))
        b = load_checkpoint_dict(os.path.join(parts, "last.pth"))
        self.assertEqual((b["epoch"], b["step"]), (2, 4))
        self.assertEqual(b["arch"], "hdcnet")
        for key, value in a["model_state_dict"].items():
            self.assertTrue(torch.equal(value, b["model_state_dict"][key]), key)
        r = run(TRAIN, "--dataset", "transcg", "--root", self.root, "--out", parts, *TINY, "--epochs", "3",
                "--no-btmfm", "--batch-size", "4", "--resume")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("batch_size", r.stderr)

    def test_synth_dataset_trains(self):
        exe = os.environ.get("HDC_EVAL_EXE")
        if not exe or not os.path.exists(exe):
            self.skipTest("HDC_EVAL_EXE (the hdc-eval binary) not set")
        root = os.path.join(self.tmp.name, "synth")
        r = subprocess.run([exe, "synth", "--layout", "transcg", "--out", root, "--scenes", "2", "--perspectives",
                            "1", "--width", "160", "--height", "90", "--seed", "5"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        out = os.path.join(self.tmp.name, "synthrun")
        r = run(TRAIN, "--dataset", "transcg", "--root", root, "--out", out, *TINY, "--max-steps", "1",
                "--batch-size", "2", "--no-smfm")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn(f"on {len(tdata.transcg_samples(root, 'train'))} frames", r.stdout)
        self.assertEqual(load_checkpoint_dict(os.path.join(out, "last.pth"))["arch"], "hdcnet")


class SafeLoading(unittest.TestCase):
    def test_custom_objects_refused(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "ns.pth")
            torch.save({"model_state_dict": {"w": torch.zeros(2)}, "args": argparse.Namespace(a=1)}, path)
            with self.assertRaisesRegex(CheckpointError, "ns.pth.*argparse"):
                load_checkpoint_dict(path)
            self.assertIsInstance(load_checkpoint_dict(path, unsafe_pickle=True)["args"], argparse.Namespace)
            plain = os.path.join(tmp, "plain.pth")
            torch.save({"lr": 1e-3, "betas": (0.9, 0.999), "x": [1.5, None, True, "s"]}, plain)
            self.assertEqual(load_checkpoint_dict(plain)["betas"], (0.9, 0.999))


if __name__ == "__main__":
    unittest.main()
