"""Model.predict against `hdc-eval run-model` on the same inputs and thread count."""
import os

import numpy as np
import pytest

import hdc_eval
from conftest import SOURCE, run_cli

WEIGHTS = os.path.join(SOURCE, "data", "demo-weights", "hdcnet-demo-smfm1-btmfm1.h5")


@pytest.fixture(scope="module")
def inputs(transcg_root):
    frame = hdc_eval.TransCG(transcg_root, split="all")[0]
    # A small crop keeps the forward pass cheap; the runner takes any size >= 49.
    return frame.rgb[:96, :128].copy(), frame.depth[:96, :128].copy()


def test_predict_matches_run_model(inputs, tmp_path):
    rgb, depth = inputs
    model = hdc_eval.Model(WEIGHTS, threads=1)
    assert model.arch == "hdcnet" and model.config["smfm"] is True
    pred = model.predict(rgb, depth)
    assert pred.dtype == np.float32 and pred.shape == depth.shape
    chw = (rgb.transpose(2, 0, 1).astype(np.float32) / np.float32(255))
    np.save(tmp_path / "rgb.npy", chw[None])
    np.save(tmp_path / "depth.npy", depth[None])
    run_cli("run-model", "--weights", WEIGHTS, "--rgb", tmp_path / "rgb.npy", "--depth", tmp_path / "depth.npy",
            "--out", tmp_path / "pred.npy", "--threads", 1)
    cli = np.load(tmp_path / "pred.npy")
    assert cli.shape == (1,) + depth.shape
    assert np.array_equal(pred, cli[0])
    # The float (3, H, W) form in [0, 1] is the same input.
    assert np.array_equal(model.predict(chw, depth), pred)


def test_predict_rejects_bad_inputs(inputs):
    rgb, depth = inputs
    model = hdc_eval.Model(WEIGHTS, threads=1)
    with pytest.raises(ValueError, match="rgb"):
        model.predict(rgb[:, :, :2], depth)
    with pytest.raises(TypeError, match="depth"):
        model.predict(rgb, (depth * 1000).astype(np.uint16))
    with pytest.raises(hdc_eval.ModelError):
        model.predict(rgb[:8, :8], depth[:8, :8])  # below the network's minimum size


def test_predict_checks_value_ranges_as_run_model_does(inputs):
    rgb, depth = inputs
    model = hdc_eval.Model(WEIGHTS, threads=1)
    chw = rgb.transpose(2, 0, 1).astype(np.float32)
    with pytest.raises(hdc_eval.IoError, match="divide it by 255"):
        model.predict(chw, depth)  # 0..255 given as float
    with pytest.raises(hdc_eval.IoError, match="millimetres"):
        model.predict(rgb, depth * 1000.0)
    with pytest.raises(hdc_eval.IoError, match="negative"):
        model.predict(rgb, depth - 5.0)
    # Another byte order is converted, not reinterpreted.
    want = model.predict(rgb, depth)
    assert np.array_equal(model.predict((chw / 255).astype(">f4"), depth.astype(">f4")),
                          model.predict((chw / 255).astype(np.float32), depth))
    assert want.shape == depth.shape


def test_prepare_changes_no_output(inputs):
    rgb, depth = inputs
    want = hdc_eval.Model(WEIGHTS, threads=1).predict(rgb, depth)
    model = hdc_eval.Model(WEIGHTS, threads=1)
    model.prepare(*depth.shape)
    assert np.array_equal(model.predict(rgb, depth), want)
    with pytest.raises(hdc_eval.ModelError, match="minimum"):
        model.prepare(8, 8)


def test_bad_weights_file_is_named(tmp_path):
    bad = tmp_path / "broken.h5"
    bad.write_bytes(b"not hdf5")
    with pytest.raises(hdc_eval.Error, match="broken.h5"):
        hdc_eval.Model(str(bad))


def test_predict_frame_is_the_main_jobs_model_method(transcg_root, tmp_path):
    h5py = pytest.importorskip("h5py")
    ds = hdc_eval.TransCG(transcg_root, split="test", camera="l515")
    out = tmp_path / "cli"
    run_cli("--dataset", "transcg", "--root", transcg_root, "--split", "test", "--camera", "l515",
            "--weights", f"demo={WEIGHTS}", "--threads", 1, "--out", out, "--no-report")
    model = hdc_eval.Model(WEIGHTS, threads=1)
    protocol = hdc_eval.protocol("transcg")
    ev = hdc_eval.Evaluator(protocol, ["demo"])
    with h5py.File(out / "predictions.h5", "r") as store:
        for frame in ds:
            pred = model.predict_frame(frame, protocol)
            assert np.array_equal(pred, store["demo/" + frame.id][()]), frame.id
            rgb, depth = hdc_eval.model_input(frame, protocol)
            assert rgb.shape == (3, 240, 320) and depth.shape == (240, 320)
            assert np.array_equal(model.predict(rgb, depth), pred)
            ev.add("demo", frame, pred)
    import json
    with open(out / "summary.json") as f:
        cli = json.load(f)["methods"]["demo"]
    ours = ev.summary()["methods"]["demo"]
    assert {k: v for k, v in ours.items() if k not in ("kind", "source")} == \
        {k: v for k, v in cli.items() if k not in ("kind", "source")}


@pytest.mark.parametrize("threads", [-1, 5000])
def test_threads_out_of_range_names_the_option(threads):
    with pytest.raises(hdc_eval.ModelError, match=f"threads {threads} is out of range") as e:
        hdc_eval.Model(WEIGHTS, threads=threads)
    assert isinstance(e.value, hdc_eval.Error)
