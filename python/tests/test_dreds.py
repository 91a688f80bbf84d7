"""The DREDS and STD readers through the module: instance maps, instance tables and the derived
mask, and frames that keep them through pickling (DataLoader workers)."""
import pickle

import numpy as np

import hdc_eval
from conftest import run_cli


def _synth(tmp_path, layout):
    root = tmp_path / layout
    run_cli("synth", "--layout", layout, "--out", root, "--seed", 7, "--perspectives", 2,
            "--width", 96, "--height", 54)
    return str(root)


def test_dreds_frames_carry_instances(tmp_path):
    root = _synth(tmp_path, "dreds")
    ds = hdc_eval.DREDS(root, split="catnovel")
    assert len(ds) == 2
    f = ds[0]
    assert f.dataset == "dreds"
    assert f.instances.dtype == np.int32 and f.instances.shape == f.mask.shape
    table = f.instance_table
    assert table and {"id", "label", "name", "material"} <= set(table[0])
    objects = [t["id"] for t in table if t["material"] in ("transparent", "specular")]
    # The mask is exactly the transparent and specular instances (upstream's default region).
    np.testing.assert_array_equal(f.mask, np.where(np.isin(f.instances, objects), 255, 0))
    assert (f.instances == 255).any()  # the DREDS background id
    copy = pickle.loads(pickle.dumps(f))
    np.testing.assert_array_equal(copy.instances, f.instances)
    assert copy.instance_table == table
    same = hdc_eval.Dataset("dreds", root, split="catnovel")[0]
    np.testing.assert_array_equal(same.gt, f.gt)


def test_std_short_meta_and_other_readers_have_no_instances(tmp_path, transcg_root):
    f = hdc_eval.STD(_synth(tmp_path, "std"))[0]
    assert f.camera == "d415"
    assert all(t["name"] == "" for t in f.instance_table)
    t = hdc_eval.TransCG(transcg_root, split="all")[0]
    assert t.instances is None and t.instance_table == []
