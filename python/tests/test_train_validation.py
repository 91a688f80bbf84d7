"""tools/train.py validates with hdc_eval.Evaluator: its validation numbers are the main job's
for the same weights (the C++ runner reproduces the PyTorch model to ~1e-5 m, so they agree to
that), and --val-out writes an OUTDIR the CLI reads."""
import json
import os
import subprocess
import sys

import pytest

from conftest import SOURCE, run_cli

TOOLS = os.path.join(SOURCE, "tools")
TINY = ["--embed-dim", "8", "--depths", "1,1,1,1", "--num-heads", "1,1,2,2", "--resnet-blocks", "1,1,1,1",
        "--decoder-width", "8", "--head-width", "4", "--btmfm-heads", "4", "--width", "64", "--height", "64",
        "--threads", "1"]


def test_training_validation_is_the_main_jobs_evaluation(transcg_root, tmp_path):
    pytest.importorskip("torch")
    out, val = tmp_path / "ckpt", tmp_path / "val"
    r = subprocess.run([sys.executable, os.path.join(TOOLS, "train.py"), "--dataset", "transcg", "--root",
                        transcg_root, "--out", str(out), *TINY, "--epochs", "1", "--batch-size", "4",
                        "--val-split", "test", "--val-out", str(val)],
                       capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
    assert r.returncode == 0, r.stdout + r.stderr
    assert "validation (test): rmse" in r.stdout
    with open(val / "epoch1" / "summary.json") as f:
        ours = json.load(f)["methods"]["model"]
    h5 = tmp_path / "w.h5"
    c = subprocess.run([sys.executable, os.path.join(TOOLS, "convert_checkpoint.py"), "--checkpoint",
                        str(out / "last.pth"), "--out", str(h5)], capture_output=True, text=True)
    assert c.returncode == 0, c.stderr
    cli_out = tmp_path / "cli"
    run_cli("--dataset", "transcg", "--root", transcg_root, "--split", "test", "--weights", f"model={h5}",
            "--threads", 1, "--out", cli_out, "--no-report")
    with open(cli_out / "summary.json") as f:
        cli = json.load(f)["methods"]["model"]
    assert ours["frames"] == cli["frames"] and ours["pixels"] == cli["pixels"]
    for key in ("rmse", "rel", "mae"):
        assert ours["metrics"][key] == pytest.approx(cli["metrics"][key], rel=1e-3, abs=1e-5), key
    run_cli("report", "--from", val / "epoch1", "--out", tmp_path / "report")
