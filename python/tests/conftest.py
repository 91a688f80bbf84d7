"""Shared fixtures of the hdc_eval pytest suite: the hdc-eval executable (HDC_EVAL_EXE), small
synthetic datasets of both layouts written by `hdc-eval synth`, and ../shared/fixtures.

Run by CTest (python/CMakeLists.txt) with PYTHONPATH pointing at the build tree's package."""
import json
import os
import subprocess
import sys

import pytest

os.environ.setdefault("OPENCV_IO_ENABLE_OPENEXR", "1")  # before any cv2 import

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))


def pytest_sessionfinish(session, exitstatus):
    # An empty collection (exit status 5) must fail loudly, never pass: say why.
    if session.testscollected == 0:
        sys.stderr.write("hdc_eval tests: no test collected (wrong path or import failure)\n")


def _exe():
    exe = os.environ.get("HDC_EVAL_EXE") or os.path.join(SOURCE, "build", "cli", "hdc-eval")
    if not os.path.exists(exe):
        pytest.fail(f"hdc-eval executable not found at {exe} (set HDC_EVAL_EXE)")
    return exe


@pytest.fixture(scope="session")
def hdc_eval_exe():
    return _exe()


def run_cli(*args, check=True):
    """Runs hdc-eval; returns the CompletedProcess (output captured)."""
    p = subprocess.run([_exe(), *map(str, args)], capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"hdc-eval {' '.join(map(str, args))} failed ({p.returncode}):\n"
                             f"{p.stdout}\n{p.stderr}")
    return p


def info_json(*args):
    return json.loads(run_cli("info", *args, "--format", "json").stdout)


@pytest.fixture(scope="session")
def transcg_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("synth") / "transcg"
    run_cli("synth", "--layout", "transcg", "--out", root, "--seed", 3, "--scenes", 3,
            "--perspectives", 2, "--width", 320, "--height", 180)
    return str(root)


@pytest.fixture(scope="session")
def cleargrasp_root(tmp_path_factory):
    root = tmp_path_factory.mktemp("synth") / "cleargrasp"
    run_cli("synth", "--layout", "cleargrasp", "--out", root, "--seed", 4, "--scenes", 1,
            "--perspectives", 2, "--width", 320, "--height", 180)
    return str(root)


@pytest.fixture(scope="session")
def cleargrasp_sample():
    shared = os.environ.get("HDC_SHARED_DIR") or os.path.join(SOURCE, "..", "shared")
    root = os.path.join(shared, "fixtures", "cleargrasp-sample")
    if not os.path.isdir(root):
        pytest.skip(f"{root} not present (real ClearGrasp fixture)")
    return os.path.abspath(root)
