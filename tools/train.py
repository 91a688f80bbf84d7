#!/usr/bin/env python3
"""Train the reference HDCNet/TDCNet on TransCG- or ClearGrasp-layout data.

  /usr/bin/python3 tools/train.py --dataset transcg|cleargrasp --root DIR [--split train]
      [--arch hdcnet|tdcnet] [--smfm/--no-smfm] [--btmfm/--no-btmfm]
      [--embed-dim E --decoder-width W ... | --config-json FILE|JSON] --out CKPT_DIR [--resume]

Defaults are the paper's settings: AdamW, lr 1e-3, batch 8, 40 epochs, 320x240 input (RGB
bilinear /255, depth/GT/mask nearest, depth in metres). Loss: masked MSE over the object mask
with GT >= 0.01 m, plus --normal-weight times the normal loss.
--val-split validates after epochs with hdc_eval.Evaluator (the main job's readers, input
preparation and scoring, so the numbers are what `hdc-eval --weights` gives) when the hdc_eval
module is importable (PYTHONPATH=build/python).
CKPT_DIR/last.pth is a training dict that tools/convert_checkpoint.py turns into a weights file.
Deterministic on CPU for a --seed; --resume continues from CKPT_DIR/last.pth exactly.
Exit status 0 on success, 1 on any error (one line on stderr).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import torch  # noqa: E402

from hdc_models.checkpoint import CheckpointError  # noqa: E402
from hdc_models.config import ConfigError  # noqa: E402
from hdc_training.data import DataError  # noqa: E402
from hdc_training.trainer import TrainError, main_error, train  # noqa: E402


def int_list(text: str):
    try:
        vals = [int(v) for v in text.replace(",", " ").split()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 4 integers like 2,2,6,2, got '{text}'") from None
    if len(vals) != 4:
        raise argparse.ArgumentTypeError(f"expected 4 integers, got {len(vals)} in '{text}'")
    return vals


def crop_size(text: str):
    try:
        h, w = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected HxW such as 128x160, got '{text}'") from None
    if min(h, w) < 49:
        raise argparse.ArgumentTypeError("crop sides must be >= 49 (the model's minimum input)")
    return [h, w]


def parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    g = ap.add_argument_group("data")
    g.add_argument("--dataset", required=True, choices=("transcg", "cleargrasp"), help="on-disk layout")
    g.add_argument("--root", required=True, help="dataset root folder")
    g.add_argument("--split", default="train",
                   help="transcg: train|test|all; cleargrasp: train (the <object>-train folders), all, "
                        "or a subset path such as synthetic-val or real-val/d435")
    g.add_argument("--camera", default="both", help="transcg: d435|l515|both")
    g.add_argument("--width", type=int, default=320, help="training width")
    g.add_argument("--height", type=int, default=240, help="training height")
    g.add_argument("--depth-min", type=float, default=None,
                   help="input/GT depth below -> 0 (default 0.3 m transcg, 0.1 m cleargrasp)")
    g.add_argument("--depth-max", type=float, default=1.5,
                   help="input/GT depth above -> 0 (cleargrasp: input clamped instead, as its evaluation)")
    g.add_argument("--crop", type=crop_size, default=None,
                   help="HxW: train on random crops of the training-size frames (an extension for cheap "
                        "CPU training; default: whole frames, as the paper)")
    g.add_argument("--cache-frames", type=int, default=256, help="prepared frames kept in memory")
    m = ap.add_argument_group("model (defaults: the paper config; a new --embed-dim also sets the ResNet "
                              "widths, head counts (head width 8) and Mamba dt rank unless given)")
    m.add_argument("--arch", default="hdcnet", choices=("hdcnet", "tdcnet"))
    m.add_argument("--smfm", action=argparse.BooleanOptionalAction, default=None, help="default: on for hdcnet")
    m.add_argument("--btmfm", action=argparse.BooleanOptionalAction, default=None, help="default: on for hdcnet")
    m.add_argument("--config-json", default=None, help="a JSON config (file or text) to start from")
    m.add_argument("--embed-dim", type=int, default=None)
    m.add_argument("--depths", type=int_list, default=None, help="Swin blocks per stage, e.g. 2,2,6,2")
    m.add_argument("--num-heads", type=int_list, default=None)
    m.add_argument("--resnet-widths", type=int_list, default=None)
    m.add_argument("--resnet-blocks", type=int_list, default=None)
    m.add_argument("--decoder-width", type=int, default=None)
    m.add_argument("--head-width", type=int, default=None)
    m.add_argument("--window-size", type=int, default=None)
    m.add_argument("--mlp-ratio", type=int, default=None)
    m.add_argument("--btmfm-heads", type=int, default=None)
    m.add_argument("--mamba-dt-rank", type=int, default=None)
    m.add_argument("--mamba-residual", action=argparse.BooleanOptionalAction, default=None)
    o = ap.add_argument_group("optimisation")
    o.add_argument("--epochs", type=int, default=40)
    o.add_argument("--batch-size", type=int, default=8)
    o.add_argument("--lr", type=float, default=1e-3)
    o.add_argument("--weight-decay", type=float, default=0.01, help="AdamW weight decay (torch default)")
    o.add_argument("--lr-schedule", default="constant", choices=("constant", "cosine"),
                   help="cosine: decays to 2%% of --lr over the run")
    o.add_argument("--warmup", type=int, default=0, help="linear warm-up steps")
    o.add_argument("--normal-weight", type=float, default=0.005,
                   help="lambda of the normal loss (the paper gives none; 0.005 is TransCG's smoothness default)")
    o.add_argument("--whole-image-weight", type=float, default=0.0,
                   help="weight of an extra MSE over every GT pixel (0 = the paper's loss)")
    o.add_argument("--seed", type=int, default=0)
    o.add_argument("--init-depth", type=float, default=0.8,
                   help="initial bias of the last conv (metres): keeps the final ReLU active at the start")
    v = ap.add_argument_group("validation (with the hdc_eval module's readers and scoring, when importable)")
    v.add_argument("--val-split", default=None,
                   help="transcg: train|test|all; cleargrasp: subset(s), comma-separated, e.g. real-val/d435 "
                        "(default: no validation)")
    v.add_argument("--val-every", type=int, default=1, help="validate every N epochs (and after the last)")
    v.add_argument("--val-frames", type=int, default=0, help="validate on the first N frames only (0 = all)")
    v.add_argument("--val-out", default=None, help="write each validation's OUTDIR to VAL_OUT/epochN")
    r = ap.add_argument_group("run")
    r.add_argument("--out", required=True, help="checkpoint folder (CKPT_DIR/last.pth)")
    r.add_argument("--resume", action="store_true", help="continue from CKPT_DIR/last.pth if it exists")
    r.add_argument("--max-steps", type=int, default=None, help="stop after this many steps in total")
    r.add_argument("--save-every", type=int, default=0, help="also checkpoint every N steps")
    r.add_argument("--log-every", type=int, default=10, help="progress line every N steps")
    r.add_argument("--device", default="cpu", help="cpu | cuda | cuda:N")
    r.add_argument("--threads", type=int, default=0, help="torch CPU threads (0: torch's default)")
    r.add_argument("--provenance", default=None, help="text stored in the config's provenance field")
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    if args.arch == "hdcnet":
        args.smfm = True if args.smfm is None else args.smfm
        args.btmfm = True if args.btmfm is None else args.btmfm
    else:
        args.smfm = bool(args.smfm)
        args.btmfm = bool(args.btmfm)
    if not (args.smfm or args.btmfm):
        args.arch = "tdcnet"  # HDCNet with both modules off is TDCNet (the weights format's arch name)
    if args.depth_min is None:
        args.depth_min = 0.3 if args.dataset == "transcg" else 0.1
    args.clamp_max = args.dataset == "cleargrasp"
    args.root = os.path.abspath(args.root)
    args.out = os.path.abspath(args.out)
    for name in ("epochs", "batch_size", "width", "height"):
        if getattr(args, name) < 1:
            return main_error(f"--{name.replace('_', '-')} must be >= 1")
    try:
        train(vars(args))
    except (TrainError, DataError, ConfigError, CheckpointError, OSError) as e:
        return main_error(str(e))
    except ValueError as e:  # e.g. an input below the model's minimum size
        return main_error(str(e))
    return 0


if __name__ == "__main__":
    sys.exit(main())
