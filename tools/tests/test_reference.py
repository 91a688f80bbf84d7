"""Tests of the Python side: reference modules vs upstream goldens, converter, golden files.

Run: /usr/bin/python3 -m unittest discover -s tools/tests -v   (CTest: tools_python_reference)
Upstream goldens are read from ../shared/fixtures beside the checkout; those tests skip with a
message where that folder is absent.
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

import h5py
import numpy as np
import torch

TOOLS = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
REPO = os.path.dirname(TOOLS)
sys.path.insert(0, TOOLS)

from hdc_models import DFNet, DFNetConfig, HDCNet, HDCNetConfig  # noqa: E402
from hdc_models.weights_io import WeightsFile, load_model  # noqa: E402

FIXTURES = os.path.join(os.path.dirname(REPO), "shared", "fixtures")
GOLDEN_DIR = os.path.join(REPO, "tests", "model", "golden")
CONVERTER = os.path.join(TOOLS, "convert_checkpoint.py")
UPSTREAM_TOL = 1e-5
torch.set_num_threads(1)


def fixture(name):
    path = os.path.join(FIXTURES, name)
    if not os.path.exists(path):
        raise unittest.SkipTest(f"shared fixture {path} absent (../shared beside the checkout)")
    return path


def run_converter(*args):
    return subprocess.run([sys.executable, CONVERTER, *args], capture_output=True, text=True)


def upstream(arch):
    folder = fixture(f"{arch}-golden")
    sd = torch.load(os.path.join(folder, "state_dict.pth"), map_location="cpu")
    rgb = torch.from_numpy(np.load(os.path.join(folder, "rgb.npy")))
    depth = torch.from_numpy(np.load(os.path.join(folder, "depth.npy")))
    pred = np.load(os.path.join(folder, "pred.npy"))
    return folder, sd, rgb, depth, pred


def build(arch):
    return HDCNet(HDCNetConfig(smfm=False, btmfm=False)) if arch == "tdcnet" else DFNet(DFNetConfig())


class UpstreamParity(unittest.TestCase):
    def check(self, arch):
        _, sd, rgb, depth, pred = upstream(arch)
        model = build(arch)
        model.load_state_dict(sd, strict=True)
        with torch.no_grad():
            out = model.eval()(rgb, depth).numpy()
        self.assertEqual(out.shape, pred.shape)
        diff = float(np.abs(out - pred).max())
        print(f"\n{arch}: max |reference - upstream golden| = {diff:.3g} m", file=sys.stderr)
        self.assertLessEqual(diff, UPSTREAM_TOL)

    def test_tdcnet_reproduces_upstream_golden(self):
        self.check("tdcnet")

    def test_dfnet_reproduces_upstream_golden(self):
        self.check("dfnet")


class ConverterRoundTrip(unittest.TestCase):
    def convert(self, arch, sd, out_dir, *extra):
        src = os.path.join(out_dir, "ckpt.pth")
        torch.save(sd, src)
        out = os.path.join(out_dir, f"{arch}.h5")
        r = run_converter("--arch", arch, "--checkpoint", src, "--out", out, *extra)
        self.assertEqual(r.returncode, 0, r.stderr)
        return out

    def check_file(self, path, arch, sd):
        with h5py.File(path, "r") as f:
            self.assertEqual(f.attrs["hdc_format"], "hdc-eval-weights")
            self.assertEqual(int(f.attrs["hdc_format_version"]), 1)
            self.assertEqual(f.attrs["hdc_format_version"].dtype, np.int32)
            self.assertEqual(f.attrs["arch"], arch)
            cfg = json.loads(f.attrs["config_json"])
            names = set(f["tensors"].keys())
            for key, value in sd.items():
                if key.endswith(("num_batches_tracked", "relative_position_index")):
                    self.assertNotIn(key, names)
                    continue
                self.assertIn(key, names)
                ds = f["tensors"][key]
                self.assertEqual(ds.dtype, np.float32, key)
                np.testing.assert_array_equal(ds[()], value.numpy(), err_msg=key)
                names.discard(key)
            self.assertEqual(names, set(), "tensors not in the checkpoint")
            for key, value in cfg.items():
                if not isinstance(value, (list, dict)):
                    self.assertIn(key, f.attrs, f"scalar config field {key} has no root attribute")
        return cfg

    def test_tdcnet_round_trip(self):
        _, sd, rgb, depth, pred = upstream("tdcnet")
        with tempfile.TemporaryDirectory() as tmp:
            out = self.convert("tdcnet", {"epoch": 3, "model_state_dict": {"module." + k: v for k, v in sd.items()}},
                               tmp, "--provenance", "upstream golden")
            cfg = self.check_file(out, "tdcnet", sd)
            self.assertEqual(set(cfg), set(HDCNetConfig().to_dict()))
            expect = dict(HDCNetConfig(smfm=False, btmfm=False, provenance="upstream golden").to_dict())
            for key, value in expect.items():
                if key != "bn_eps":
                    self.assertEqual(cfg[key], value, key)
            eps = cfg["bn_eps"]
            bns = [k[: -len(".running_var")] for k in sd if k.endswith(".running_var")]
            self.assertEqual(sorted(eps), sorted(bns))
            for name in ("decoder.up1.up_net.1", "decoder.up2.up_net.1", "decoder.up3.up_net.1"):
                self.assertEqual(eps[name], 128.0)
            self.assertEqual(eps["decoder.up4.up_net.1"], 64.0)
            self.assertEqual(eps["final.1"], 64.0)
            self.assertEqual(eps["resnet.bn1"], 1e-5)
            self.assertEqual(eps["decoder.up1._net.1"], 1e-5)
            # The written file alone reproduces the upstream output.
            model, _ = load_model(out)
            with torch.no_grad():
                self.assertLessEqual(float(np.abs(model(rgb, depth).numpy() - pred).max()), UPSTREAM_TOL)

    def test_dfnet_round_trip(self):
        _, sd, _, _, _ = upstream("dfnet")
        with tempfile.TemporaryDirectory() as tmp:
            cfg = self.check_file(self.convert("dfnet", {"state_dict": sd}, tmp), "dfnet", sd)
            self.assertEqual((cfg["in_channels"], cfg["hidden"], cfg["L"], cfg["k"]), (4, 64, 5, 12))
            self.assertTrue(all(v == 1e-5 for v in cfg["bn_eps"].values()))
            self.assertEqual(len(cfg["bn_eps"]), sum(k.endswith(".running_var") for k in sd))

    def test_hdcnet_round_trip_reduced(self):
        torch.manual_seed(0)
        cfg = HDCNetConfig(embed_dim=8, depths=[2, 1, 1, 2], num_heads=[2, 2, 4, 8], resnet_widths=[8, 16, 32, 64],
                           resnet_blocks=[1, 1, 1, 1], decoder_width=16, head_width=8, mamba_dt_rank=4)
        model = HDCNet(cfg)
        sd = model.state_dict()
        with tempfile.TemporaryDirectory() as tmp:
            out = self.convert("hdcnet", sd, tmp, "--smfm", "--btmfm")
            got = self.check_file(out, "hdcnet", sd)
            for key in ("smfm", "btmfm", "embed_dim", "depths", "num_heads", "resnet_widths", "resnet_blocks",
                        "decoder_width", "head_width", "mamba_dt_rank", "mamba_d_state", "smfm_reduction",
                        "smfm_branches", "btmfm_mlp_ratio", "mamba_expand", "mamba_d_conv"):
                self.assertEqual(got[key], cfg.to_dict()[key], key)
            self.assertEqual(got["bn_eps"]["decoder.up1.up_net.1"], 16.0)
            self.assertEqual(got["bn_eps"]["final.1"], 8.0)
            r = run_converter("--arch", "hdcnet", "--checkpoint", os.path.join(tmp, "ckpt.pth"), "--out",
                              os.path.join(tmp, "x.h5"), "--no-btmfm")
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("btmfm", r.stderr)


class ConverterRefusals(unittest.TestCase):
    def refuse(self, sd, *args, arch="tdcnet"):
        with tempfile.TemporaryDirectory() as tmp:
            src = os.path.join(tmp, "bad.pth")
            torch.save(sd, src)
            out = os.path.join(tmp, "out.h5")
            r = run_converter("--arch", arch, "--checkpoint", src, "--out", out, *args)
            self.assertNotEqual(r.returncode, 0)
            self.assertFalse(os.path.exists(out), "no output on refusal")
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            return r.stderr

    @classmethod
    def setUpClass(cls):
        torch.manual_seed(0)
        cls.sd = HDCNet(HDCNetConfig(smfm=False, btmfm=False)).state_dict()

    def test_missing_key(self):
        sd = dict(self.sd)
        del sd["decoder.MFFM2.fusionmoudle.conv.bias"]
        self.assertIn("decoder.MFFM2.fusionmoudle.conv.bias", self.refuse(sd))

    def test_missing_key_used_for_inference(self):
        sd = dict(self.sd)
        del sd["decoder.up1.up_net.0.weight"]
        self.assertIn("decoder.up1.up_net.0.weight", self.refuse(sd))

    def test_wrong_shape(self):
        sd = dict(self.sd)
        sd["encoder.layers.2.blocks.3.mlp.fc2.weight"] = torch.zeros(96, 100)
        msg = self.refuse(sd)
        self.assertIn("encoder.layers.2.blocks.3.mlp.fc2.weight", msg)
        self.assertIn("mis-shaped", msg)

    def test_unexpected_key(self):
        sd = dict(self.sd)
        sd["decoder.extra.weight"] = torch.zeros(3)
        self.assertIn("decoder.extra.weight", self.refuse(sd))

    def test_unknown_arch(self):
        self.assertIn("resnet50", self.refuse(self.sd, arch="resnet50"))

    def test_fusion_tensors_with_tdcnet_arch(self):
        sd = HDCNet(HDCNetConfig(embed_dim=8, num_heads=[1, 2, 4, 8], resnet_widths=[8, 16, 32, 64])).state_dict()
        self.assertIn("smfm", self.refuse(sd))

    def test_not_a_checkpoint(self):
        with tempfile.TemporaryDirectory() as tmp:
            src = os.path.join(tmp, "junk.pth")
            with open(src, "w") as f:
                f.write("not a checkpoint")
            r = run_converter("--arch", "tdcnet", "--checkpoint", src, "--out", os.path.join(tmp, "o.h5"))
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("junk.pth", r.stderr)


class CommittedGoldens(unittest.TestCase):
    """The committed golden files are what the reference computes for their weights and inputs."""

    def test_goldens_reproduce(self):
        names = sorted(n for n in os.listdir(GOLDEN_DIR) if n.endswith(".h5"))
        self.assertEqual(len([n for n in names if n.startswith("hdcnet-")]), 8, names)
        self.assertEqual(len([n for n in names if n.startswith("dfnet-")]), 2, names)
        for name in names:
            path = os.path.join(GOLDEN_DIR, name)
            self.assertLess(os.path.getsize(path), 2_000_000, name)
            model, wf = load_model(path)
            cfg = wf.config
            if name.startswith("dfnet-"):
                self.assertEqual(wf.arch, "dfnet")
            else:
                self.assertIn(f"smfm{int(cfg['smfm'])}-btmfm{int(cfg['btmfm'])}", name)
                self.assertEqual(wf.arch, "hdcnet" if (cfg["smfm"] or cfg["btmfm"]) else "tdcnet")
            g = wf.golden
            h, w = g["depth"].shape[1:]
            self.assertIn(f"{h}x{w}", name)
            self.assertEqual(g["rgb"].shape, (1, 3, h, w))
            self.assertGreater(float((g["depth"] == 0).mean()), 0.03, "depth has holes")
            with torch.no_grad():
                out = model(torch.from_numpy(g["rgb"]), torch.from_numpy(g["depth"])).numpy()
            self.assertLessEqual(float(np.abs(out - g["pred"]).max()), 1e-5, name)
            self.assertGreater(float(g["pred"].std()), 0.02, f"{name}: output nearly constant")
            if wf.arch != "dfnet":
                self.assertGreater(float((g["pred"] > 0).mean()), 0.5, f"{name}: output mostly clipped")

    def test_modules_change_the_output(self):
        """Each fusion module matters in the goldens (a golden that ignores it would test nothing)."""
        path = os.path.join(GOLDEN_DIR, "hdcnet-smfm1-btmfm1-250x333.h5")
        model, wf = load_model(path)
        g = wf.golden
        rgb, depth = torch.from_numpy(g["rgb"]), torch.from_numpy(g["depth"])
        for flag in ("smfm", "btmfm"):
            setattr(model.cfg, flag, False)
            with torch.no_grad():
                out = model(rgb, depth).numpy()
            setattr(model.cfg, flag, True)
            self.assertGreater(float(np.abs(out - g["pred"]).max()), 1e-2, flag)


class OddSizes(unittest.TestCase):
    def test_any_size_runs(self):
        torch.manual_seed(0)
        model = HDCNet(HDCNetConfig(embed_dim=8, depths=[2, 2, 2, 2], num_heads=[1, 2, 4, 8],
                                    resnet_widths=[8, 16, 32, 64], decoder_width=16, head_width=8,
                                    mamba_dt_rank=4)).eval()
        for h, w in ((240, 320), (250, 333), (97, 131), (49, 65)):
            with torch.no_grad():
                out = model(torch.rand(1, 3, h, w), torch.rand(1, h, w))
            self.assertEqual(tuple(out.shape), (1, h, w))
            self.assertTrue(torch.isfinite(out).all())
        with self.assertRaisesRegex(ValueError, "too small"):
            model(torch.rand(1, 3, 48, 100), torch.rand(1, 48, 100))

    def test_dfnet_any_size_runs(self):
        torch.manual_seed(0)
        model = DFNet(DFNetConfig(hidden=8, L=2, k=4)).eval()
        for h, w in ((240, 320), (250, 333), (17, 5)):
            with torch.no_grad():
                out = model(torch.rand(1, 3, h, w), torch.rand(1, h, w))
            self.assertEqual(tuple(out.shape), (1, h, w))


if __name__ == "__main__":
    unittest.main()
