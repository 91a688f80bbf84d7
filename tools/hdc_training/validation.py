"""Validation during training with hdc-eval's own scoring: the hdc_eval module (python/, built by
the root CMake) reads the validation frames with the exact readers, prepares the network input as
the main job's model methods do (hdc_eval.model_input) and scores with hdc_eval.Evaluator, so the
numbers are the ones `hdc-eval --weights` reports for the converted checkpoint. Without the
module, validation is unavailable (the trainer says so and trains on)."""
from __future__ import annotations

import os
from typing import Dict, Optional

import torch


def load_module():
    """The hdc_eval module, or None when it is not importable (not built / not on PYTHONPATH)."""
    try:
        import hdc_eval
    except ImportError:
        return None
    return hdc_eval


def open_validation(hdc_eval, opts: Dict):
    """(dataset, protocol) of the --val-split selection under the dataset's own protocol with the
    training depth range (the main job's --min-depth / --max-depth)."""
    if opts["dataset"] == "transcg":
        ds = hdc_eval.TransCG(opts["root"], split=opts["val_split"],
                              camera=None if opts.get("camera", "both") == "both" else opts["camera"])
        name = "transcg"
    else:
        ds = hdc_eval.ClearGrasp(opts["root"], subset=opts["val_split"].split(","))
        name = "cleargrasp"
    protocol = hdc_eval.protocol(name, min_depth=float(opts["depth_min"]), max_depth=float(opts["depth_max"]))
    return ds, protocol


def validate(hdc_eval, model: torch.nn.Module, opts: Dict, device, epoch: int,
             out_dir: Optional[str] = None) -> Dict:
    """Scores the model on the validation frames; returns summary.json's metrics of method
    `model` (rmse, rel, mae, d105, d110, d125) and writes OUTDIR when out_dir is given."""
    ds, protocol = open_validation(hdc_eval, opts)
    limit = int(opts.get("val_frames") or 0)
    ev = hdc_eval.Evaluator(protocol, ["model"])
    was_training = model.training
    model.eval()
    try:
        with torch.no_grad():
            for i, frame in enumerate(ds):
                if limit and i >= limit:
                    break
                rgb, depth = hdc_eval.model_input(frame, protocol)
                pred = model(torch.from_numpy(rgb)[None].to(device), torch.from_numpy(depth)[None].to(device))
                ev.add("model", frame, pred.reshape(depth.shape).cpu())
    finally:
        model.train(was_training)
    if out_dir:
        ev.write(os.path.join(out_dir, f"epoch{epoch}"))
    return ev.summary()["methods"]["model"]["metrics"]
