#!/usr/bin/env python3
"""Convert a PyTorch checkpoint of TDCNet / HDCNet / DFNet into hdc-eval's HDF5 weights format v1.

  python3 tools/convert_checkpoint.py [--arch tdcnet|hdcnet|dfnet] --checkpoint FILE.pth --out FILE.h5
      [--smfm/--no-smfm] [--btmfm/--no-btmfm] [--provenance TEXT]

The checkpoint (a bare state_dict, or a training dict holding it under model_state_dict,
state_dict, model, ...; a DataParallel `module.` prefix is stripped) must load strictly into the
reference module of tools/hdc_models; anything it cannot map is refused with one line naming the
keys. The widths are inferred from the tensor shapes; fields that shapes do not determine come
from the flags below, else from the training dict's `config` entry (tools/train.py saves one; it
is then authoritative, bn_eps included, and must agree with the shapes), else from the defaults.
--arch may be left out when the checkpoint names it (`arch` entry). Exit status 0 on success, 1 on
any error.
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import torch  # noqa: E402

from hdc_models.checkpoint import CheckpointError, model_from_state_dict, read_checkpoint, sha256_of  # noqa: E402
from hdc_models.config import ConfigError  # noqa: E402
from hdc_models.weights_io import write_weights  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arch", default=None, help="tdcnet | hdcnet | dfnet (default: the checkpoint's 'arch' entry)")
    ap.add_argument("--checkpoint", required=True, help="PyTorch .pth file")
    ap.add_argument("--out", required=True, help="output .h5 (written atomically)")
    ap.add_argument("--smfm", action=argparse.BooleanOptionalAction, default=None,
                    help="hdcnet: assert the checkpoint has (or has not) SMFM; default: from the tensors")
    ap.add_argument("--btmfm", action=argparse.BooleanOptionalAction, default=None,
                    help="hdcnet: assert the checkpoint has (or has not) BTMFM; default: from the tensors")
    ap.add_argument("--btmfm-heads", type=int, default=None,
                    help="BTMFM attention heads (not in the shapes; default: saved config, else 8)")
    ap.add_argument("--mamba-residual", action=argparse.BooleanOptionalAction, default=None,
                    help="residual around the BTMFM Mamba step (not in the shapes; default: saved config, else off)")
    ap.add_argument("--smfm-reduction", type=int, default=None,
                    help="SMFM reduction (default: saved config, else from the shapes)")
    ap.add_argument("--train-width", type=int, default=None, help="default: saved config, else 320")
    ap.add_argument("--train-height", type=int, default=None, help="default: saved config, else 240")
    ap.add_argument("--provenance", default=None, help="what trained/produced these weights")
    ap.add_argument("--compress", action="store_true",
                    help="gzip+shuffle the tensors (smaller files; all-zero unused tensors cost nothing)")
    ap.add_argument("--unsafe-pickle", action="store_true",
                    help="allow checkpoints that pickle custom objects (only for files you trust)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    try:
        if args.arch is not None and args.arch not in ("tdcnet", "hdcnet", "dfnet"):
            raise CheckpointError(f"unknown --arch '{args.arch}' (expected tdcnet, hdcnet or dfnet)")
        if not os.path.isfile(args.checkpoint):
            raise CheckpointError(f"{args.checkpoint}: no such file")
        sd, meta = read_checkpoint(args.checkpoint, unsafe_pickle=args.unsafe_pickle)
        saved_arch = meta.get("arch")
        if args.arch is None:
            if saved_arch is None:
                raise CheckpointError(f"{args.checkpoint}: the checkpoint does not name its arch; pass --arch")
            args.arch = saved_arch
        elif saved_arch is not None and saved_arch != args.arch:
            raise CheckpointError(f"{args.checkpoint}: --arch {args.arch}, but the checkpoint says arch '{saved_arch}'")
        if args.arch == "dfnet" and (args.smfm or args.btmfm):
            raise CheckpointError("--smfm/--btmfm apply to hdcnet only")
        provenance = args.provenance
        conversion = (f"converted by tools/convert_checkpoint.py from {os.path.basename(args.checkpoint)} "
                      f"(sha256 {sha256_of(args.checkpoint)})")
        if provenance is None:
            saved = (meta.get("config") or {}).get("provenance")
            provenance = f"{saved}; {conversion}" if saved else conversion
        opts = dict(train_width=args.train_width, train_height=args.train_height, provenance=provenance)
        if args.arch != "dfnet":
            opts.update(smfm=args.smfm, btmfm=args.btmfm, btmfm_heads=args.btmfm_heads,
                        mamba_residual=args.mamba_residual, smfm_reduction=args.smfm_reduction)
        model, cfg = model_from_state_dict(args.arch, sd, args.checkpoint, saved_config=meta.get("config"), **opts)
        write_weights(args.out, args.arch, cfg.to_dict(), model.state_dict(), compress=args.compress)
    except (CheckpointError, ConfigError, OSError) as e:
        print(f"convert_checkpoint: error: {e}", file=sys.stderr)
        return 1
    print(f"wrote {args.out} (arch {args.arch}, {sum(p.numel() for p in model.parameters())} parameters)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
