"""Bad input raises a Python exception carrying the library's message: the file, frame, field."""
import shutil

import numpy as np
import pytest

import hdc_eval


def test_missing_root_names_it(tmp_path):
    with pytest.raises(hdc_eval.IoError) as e:
        hdc_eval.TransCG(str(tmp_path / "nowhere"))
    assert str(tmp_path / "nowhere") in str(e.value)
    assert isinstance(e.value, hdc_eval.Error) and isinstance(e.value, RuntimeError)
    with pytest.raises(hdc_eval.IoError):
        hdc_eval.TransCG(str(tmp_path), split="validation")


def test_corrupt_depth_names_file_and_frame(transcg_root, tmp_path):
    root = tmp_path / "t"
    shutil.copytree(transcg_root, root)
    ds = hdc_eval.TransCG(str(root), split="all")
    frame = ds[1]
    bad = frame.sources["gt"]
    with open(bad, "r+b") as f:
        f.seek(60)
        f.write(b"\0" * 200)
    with pytest.raises(hdc_eval.IoError) as e:
        ds[1]
    assert bad in str(e.value) and frame.id in str(e.value)
    assert e.value.file == bad and e.value.frame_id == frame.id and e.value.problem
    # The same error arrives through the background decoding of iteration.
    with pytest.raises(hdc_eval.IoError, match=frame.id):
        list(ds)
    ds[0]  # other frames still load


def test_bad_predictions(transcg_root):
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))
    frame = ds[0]
    with pytest.raises(TypeError, match="float"):
        hdc_eval.score((frame.gt * 1000).astype(np.uint16), frame, "transcg")
    with pytest.raises(ValueError, match=r"\(H, W\)"):
        hdc_eval.score(np.zeros((2, 3, 4), np.float32), frame, "transcg")
    with pytest.raises(hdc_eval.MetricsError, match="no-such"):
        hdc_eval.score(frame.gt, frame, "no-such")
    with pytest.raises(hdc_eval.MetricsError):
        hdc_eval.Evaluator("transcg", [])
    with pytest.raises(hdc_eval.MetricsError, match="twice"):
        hdc_eval.Evaluator("transcg", ["a", "a"])
    with pytest.raises(hdc_eval.MetricsError, match="no frame"):
        hdc_eval.Evaluator("transcg", ["a"]).summary()


def test_one_selection_per_evaluator(transcg_root):
    a = hdc_eval.TransCG(transcg_root, split="train", parts=("depth", "gt", "mask"))
    b = hdc_eval.TransCG(transcg_root, split="test", parts=("depth", "gt", "mask"))
    ev = hdc_eval.Evaluator("transcg", ["m"])
    ev.add("m", a[0], a[0].gt)
    with pytest.raises(hdc_eval.MetricsError, match="another dataset selection"):
        ev.add("m", b[0], b[0].gt)
