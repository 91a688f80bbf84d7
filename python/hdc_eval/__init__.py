"""hdc_eval: hdc-eval's exact dataset readers, evaluation protocols, scoring and CPU model
runner inside Python (and PyTorch) loops.

    import hdc_eval
    test = hdc_eval.TransCG("/data/transcg", split="test", parts=("depth", "gt", "mask"))
    ev = hdc_eval.Evaluator("transcg", ["mine"])
    for frame in test:                     # decoded ahead on background threads
        ev.add("mine", frame, my_prediction(frame))
    print(ev.summary()["methods"]["mine"]["metrics"])
    ev.write("runs/mine")                  # the main job's OUTDIR: hdc-eval report --from runs/mine

Frames give numpy arrays: rgb (H, W, 3) uint8 R,G,B (None when parts= leaves it out), depth
and gt (H, W) float32 metres (0 = no depth), mask (H, W) uint8 (255 = object), intrinsics (3x3
float64), and id, camera, scene_type. Depth and GT are bit-identical to the official loaders
(TransCG: float32(png) / 1000 or / 4000; ClearGrasp: the EXR's float32).

Errors raise hdc_eval.IoError (bad data; .file, .frame_id, .field), MetricsError (bad request),
ModelError (weights / model input), JobError (an output folder or job request that does not make
a run), CalibError or ReportsError, all subclasses of hdc_eval.Error (a RuntimeError): every
library error is an hdc_eval.Error.
"""
from . import _native
from ._native import (  # noqa: F401
    CalibError,
    Dataset,
    Error,
    Evaluator,
    Frame,
    IoError,
    JobError,
    MetricsError,
    Model,
    ModelError,
    Protocol,
    ReportsError,
    __version__,
    model_input,
    protocol,
    protocol_names,
    score,
)

# One Dataset class per dataset reader lib/io registers (TransCG, ClearGrasp, ...), made by the
# extension from that registry.
globals().update({cls.__name__: cls for cls in _native.reader_classes})

__all__ = sorted(["CalibError", "Dataset", "Error", "Evaluator", "Frame", "IoError", "JobError",
                  "MetricsError", "Model", "ModelError", "Protocol", "ReportsError", "model_input",
                  "protocol", "protocol_names", "score"]
                 + [cls.__name__ for cls in _native.reader_classes])
