"""HDF5 weights format v1 (hdc-eval-weights): writer and reader.

Root attributes: hdc_format, hdc_format_version (int32), arch, config_json, and each scalar config
field again (bool/int as int32, float as float64, str as UTF-8 variable-length string).
/tensors: one float32 dataset per state_dict entry named by its key; num_batches_tracked and the
recomputable relative_position_index are dropped. Optional /golden: rgb, depth, pred (float32).
"""
from __future__ import annotations

import json
import os
import tempfile
from typing import Dict, Optional

import h5py
import numpy as np
import torch

FORMAT_NAME = "hdc-eval-weights"
FORMAT_VERSION = 1
ARCHES = ("tdcnet", "hdcnet", "dfnet")
DROPPED_SUFFIXES = ("num_batches_tracked", "relative_position_index")


def exported_tensors(state_dict: Dict[str, torch.Tensor]) -> Dict[str, np.ndarray]:
    out = {}
    for key, value in state_dict.items():
        if key.endswith(DROPPED_SUFFIXES):
            continue
        out[key] = value.detach().cpu().to(torch.float32).contiguous().numpy()
    return out


def _create_file(path: str) -> h5py.File:
    """A new file without object timestamps (so regenerated files are byte-identical), HDF5 1.10
    format (compact single-chunk indexes), links kept in creation order."""
    fapl = h5py.h5p.create(h5py.h5p.FILE_ACCESS)
    fapl.set_libver_bounds(h5py.h5f.LIBVER_LATEST, h5py.h5f.LIBVER_LATEST)
    fcpl = h5py.h5p.create(h5py.h5p.FILE_CREATE)
    fcpl.set_obj_track_times(False)
    fcpl.set_link_creation_order(h5py.h5p.CRT_ORDER_TRACKED | h5py.h5p.CRT_ORDER_INDEXED)
    fid = h5py.h5f.create(path.encode(), h5py.h5f.ACC_TRUNC, fapl=fapl, fcpl=fcpl)
    return h5py.File(fid)


def _create_group(parent: h5py.Group, name: str) -> h5py.Group:
    gcpl = h5py.h5p.create(h5py.h5p.GROUP_CREATE)
    gcpl.set_obj_track_times(False)
    gcpl.set_link_creation_order(h5py.h5p.CRT_ORDER_TRACKED | h5py.h5p.CRT_ORDER_INDEXED)
    return h5py.Group(h5py.h5g.create(parent.id, name.encode(), gcpl=gcpl))


def write_weights(path: str, arch: str, config: dict, state_dict: Dict[str, torch.Tensor],
                  golden: Optional[Dict[str, np.ndarray]] = None, compress: bool = False) -> None:
    """Write atomically: a temp file in the destination folder, then os.replace."""
    if arch not in ARCHES:
        raise ValueError(f"unknown arch '{arch}' (expected one of {', '.join(ARCHES)})")
    path = os.path.abspath(path)
    folder = os.path.dirname(path)
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".h5", dir=folder)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    opts = dict(compression="gzip", compression_opts=9, shuffle=True) if compress else {}
    try:
        with _create_file(tmp) as f:
            f.attrs["hdc_format"] = FORMAT_NAME
            f.attrs["hdc_format_version"] = np.int32(FORMAT_VERSION)
            f.attrs["arch"] = arch
            f.attrs["config_json"] = json.dumps(config)
            for key, value in config.items():
                if isinstance(value, bool):
                    f.attrs[key] = np.int32(value)
                elif isinstance(value, int):
                    f.attrs[key] = np.int32(value)
                elif isinstance(value, float):
                    f.attrs[key] = np.float64(value)
                elif isinstance(value, str):
                    f.attrs[key] = value
            g = _create_group(f, "tensors")
            for key, arr in exported_tensors(state_dict).items():
                g.create_dataset(key, data=arr, dtype="<f4", track_times=False, **(opts if arr.size >= 64 else {}))
            if golden is not None:
                gg = _create_group(f, "golden")
                for key in ("rgb", "depth", "pred"):
                    gg.create_dataset(key, data=np.ascontiguousarray(golden[key], dtype=np.float32), dtype="<f4",
                                      track_times=False, **opts)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


class WeightsFile:
    """What a weights file holds: arch, config dict, float32 tensors, optional golden arrays."""

    def __init__(self, path: str):
        self.path = path
        with h5py.File(path, "r") as f:
            fmt = f.attrs.get("hdc_format")
            if fmt != FORMAT_NAME:
                raise ValueError(f"{path}: not an hdc-eval weights file (hdc_format={fmt!r})")
            version = int(f.attrs.get("hdc_format_version", -1))
            if version != FORMAT_VERSION:
                raise ValueError(f"{path}: unsupported hdc_format_version {version}")
            self.arch = str(f.attrs["arch"])
            self.config = json.loads(f.attrs["config_json"])
            self.tensors = {k: np.asarray(v[()]) for k, v in f["tensors"].items()}
            self.golden = {k: np.asarray(v[()]) for k, v in f["golden"].items()} if "golden" in f else None

    def state_dict(self) -> Dict[str, torch.Tensor]:
        return {k: torch.from_numpy(v.copy()) for k, v in self.tensors.items()}


def build_model(arch: str, config: dict):
    """Instantiate the reference module for a weights file's arch and config."""
    from .config import DFNetConfig, HDCNetConfig
    from .dfnet import DFNet
    from .hdcnet import HDCNet

    if arch == "dfnet":
        return DFNet(DFNetConfig.from_dict(config))
    if arch in ("tdcnet", "hdcnet"):
        return HDCNet(HDCNetConfig.from_dict(config))
    raise ValueError(f"unknown arch '{arch}'")


def load_model(path: str):
    """Reference module with the weights of an hdc-eval weights file (eval mode)."""
    wf = WeightsFile(path)
    model = build_model(wf.arch, wf.config)
    missing, unexpected = model.load_state_dict(wf.state_dict(), strict=False)
    missing = [k for k in missing if not k.endswith(DROPPED_SUFFIXES)]
    if missing or unexpected:
        raise ValueError(f"{path}: tensors do not match the config: missing {missing[:5]}, unexpected {unexpected[:5]}")
    return model.eval(), wf
