"""tools/export_onnx.py on the committed reduced-width goldens: the export is a valid ONNX graph
(onnx's checker, where python3-onnx is installed) with the runner's input and output names and
shapes; ONNX Runtime parity is checked by the script itself where HDC_ORT_PREFIX is set."""
import os
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

import export_onnx  # noqa: E402

GOLDEN = os.path.join(os.path.dirname(os.path.dirname(HERE)), "tests", "model", "golden")


class ExportOnnx(unittest.TestCase):
    def export(self, name: str, height: int = 240, width: int = 320) -> dict:
        with tempfile.TemporaryDirectory() as tmp:
            out = os.path.join(tmp, "model.onnx")
            result = export_onnx.export(os.path.join(GOLDEN, name), out, height, width, 13, None,
                                        os.environ.get("HDC_ORT_PREFIX"))
            self.assertTrue(os.path.getsize(out) > 0)
            self.assertFalse(os.path.exists(out + ".tmp"))
            try:
                import onnx
            except ImportError:
                return result
            model = onnx.load(out)
            onnx.checker.check_model(model)
            dims = {v.name: [d.dim_value for d in v.type.tensor_type.shape.dim]
                    for v in list(model.graph.input) + list(model.graph.output)}
            # The output's size may stay symbolic (DFNet crops with slices); its rank is fixed.
            self.assertEqual(len(dims.pop("pred")), 3)
            self.assertEqual(dims, {"rgb": [1, 3, height, width], "depth": [1, height, width]})
            self.assertEqual(result["onnx_checker"], "ok")
            return result

    def test_tdcnet_and_dfnet_export(self):
        for name, arch in (("hdcnet-smfm0-btmfm0-240x320.h5", "tdcnet"), ("dfnet-240x320.h5", "dfnet")):
            with self.subTest(name=name):
                result = self.export(name)
                self.assertEqual(result["arch"], arch)
                if result["max_abs_ort_vs_torch"] is not None:
                    self.assertLess(result["max_abs_ort_vs_torch"], 1e-4)

    def test_odd_decoder_maps_are_refused(self):
        # 250x333: the decoder's ceil-mode pools meet odd maps, which ONNX's pool would not match.
        with self.assertRaises(SystemExit) as cm:
            self.export("hdcnet-smfm0-btmfm0-250x333.h5", 250, 333)
        self.assertIn("ceil-mode", str(cm.exception))


if __name__ == "__main__":
    unittest.main()
