"""Datasets and frames pickle, so they serve a torch DataLoader with worker processes."""
import pickle

import numpy as np
import pytest

import hdc_eval


def same_frame(a, b):
    assert (a.id, a.dataset, a.camera, a.scene_type, a.index) == (b.id, b.dataset, b.camera, b.scene_type, b.index)
    for name in ("depth", "gt", "mask"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and np.array_equal(x.view(np.uint8), y.view(np.uint8)), name
    assert (a.rgb is None) == (b.rgb is None)
    if a.rgb is not None:
        assert np.array_equal(a.rgb, b.rgb)
    assert np.array_equal(a.intrinsics, b.intrinsics)
    assert a.sources == b.sources


def test_pickle_round_trip(transcg_root, cleargrasp_root):
    for ds in (hdc_eval.TransCG(transcg_root, split="all", camera="l515"),
               hdc_eval.ClearGrasp(cleargrasp_root, subset=["real-val/d435"], parts=("depth", "gt", "mask"))):
        copy = pickle.loads(pickle.dumps(ds))
        assert type(copy) is type(ds) and copy.ids() == ds.ids() and copy.parts == ds.parts
        same_frame(pickle.loads(pickle.dumps(ds[0])), ds[0])


def test_dataloader_with_two_workers(transcg_root):
    torch = pytest.importorskip("torch")
    ds = hdc_eval.TransCG(transcg_root, split="all")
    # spawn: the workers get the dataset by pickling (fork would copy it).
    loader = torch.utils.data.DataLoader(ds, batch_size=None, num_workers=2, multiprocessing_context="spawn")
    frames = list(loader)
    assert [f.id for f in frames] == ds.ids()
    for f in frames:
        same_frame(f, ds[f.index])
    # Frames scored in the main process from worker-decoded frames give the same numbers.
    ev = hdc_eval.Evaluator("transcg", ["gt"])
    for f in frames:
        assert ev.add("gt", f, f.gt) == hdc_eval.score(f.gt, ds[f.index], "transcg")
    assert ev.summary()["frames_total"] == len(ds)


def test_dataloader_collate_to_tensors(transcg_root):
    torch = pytest.importorskip("torch")
    ds = hdc_eval.TransCG(transcg_root, split="all", parts=("depth", "gt", "mask"))

    def collate(frames):
        return frames, torch.stack([torch.from_numpy(f.depth) for f in frames])

    loader = torch.utils.data.DataLoader(ds, batch_size=4, num_workers=2, collate_fn=collate)
    seen = []
    for frames, depth in loader:
        assert depth.shape == (len(frames), ds[0].height, ds[0].width)
        seen += [f.id for f in frames]
    assert seen == ds.ids()
