"""Reading PyTorch checkpoints (bare state_dicts or training dicts) into the reference modules.

The config is inferred from tensor shapes where shapes determine it; the rest (btmfm_heads,
mamba_residual, train size, and smfm_reduction where the hidden width is clamped at 1) comes
from the caller. Whatever is inferred, the checkpoint must then load strictly into the module.
"""
from __future__ import annotations

import hashlib
import math
import pickle
import re
import types
from typing import Dict, Optional

import torch

from .config import ConfigError, DFNetConfig, HDCNetConfig
from .dfnet import DFNet
from .hdcnet import HDCNet
from .swin import relative_position_index

WRAPPER_KEYS = ("model_state_dict", "state_dict", "model", "net", "module")
OPTIONAL_SUFFIXES = ("num_batches_tracked", "relative_position_index")


class CheckpointError(ValueError):
    """A checkpoint that cannot be mapped onto the reference module (message names the keys)."""


def sha256_of(path: str) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _is_tensor_dict(obj) -> bool:
    return isinstance(obj, dict) and len(obj) > 0 and all(isinstance(v, torch.Tensor) for v in obj.values())


class _RestrictedUnpickler(pickle.Unpickler):
    """pickle.Unpickler that constructs only what torch's weights-only loader allows (tensors,
    storages, dtypes, OrderedDict, ...). Unlike torch 1.13's own weights-only unpickler it knows
    every opcode, so the plain floats of a training dict (optimizer hyper-parameters, config
    values) load too."""

    def find_class(self, module, name):
        from torch._weights_only_unpickler import _get_allowed_globals

        allowed = _get_allowed_globals()
        full = f"{module}.{name}"
        if full in allowed:
            return allowed[full]
        raise pickle.UnpicklingError(f"refusing to load the global {full} (not a tensor type)")


_restricted_pickle = types.ModuleType("hdc_restricted_pickle")
_restricted_pickle.Unpickler = _RestrictedUnpickler
_restricted_pickle.load = lambda f, **kw: _RestrictedUnpickler(f, **kw).load()
_restricted_pickle.__name__ = "hdc_restricted_pickle"


def _restricted_torch_load(path: str):
    """torch.load through _RestrictedUnpickler. torch 1.13's torch.load ignores pickle_module
    unless weights_only is set (and then uses its own unpickler, which lacks the float opcode),
    so its two loaders are called directly where they exist; elsewhere weights_only=True (torch
    >= 2 reads floats)."""
    from torch import serialization as ser

    if not all(hasattr(ser, n) for n in ("_open_file_like", "_is_zipfile", "_open_zipfile_reader", "_load",
                                         "_legacy_load")):
        return torch.load(path, map_location="cpu", weights_only=True)
    with ser._open_file_like(path, "rb") as f:
        if ser._is_zipfile(f):
            with ser._open_zipfile_reader(f) as z:
                return ser._load(z, "cpu", _restricted_pickle, encoding="utf-8")
        return ser._legacy_load(f, "cpu", _restricted_pickle, encoding="utf-8")


def load_checkpoint_dict(path: str, unsafe_pickle: bool = False):
    """torch.load of FILE.pth onto the CPU; unless unsafe_pickle, only tensors and plain values
    (dict, list, tuple, str, int, float, bool, None) are constructed."""
    try:
        if unsafe_pickle:
            return torch.load(path, map_location="cpu")
        return _restricted_torch_load(path)
    except Exception as e:  # noqa: BLE001 - torch raises many types here
        first = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        hint = "" if unsafe_pickle else " (if it pickles custom objects and you trust it, pass --unsafe-pickle)"
        raise CheckpointError(f"{path}: cannot read as a PyTorch checkpoint: {first}{hint}") from e


def read_checkpoint(path: str, unsafe_pickle: bool = False):
    """(state_dict, metadata) of FILE.pth: the model tensors of a bare state_dict or of one nested
    under a usual training key (DataParallel `module.` prefix removed), and the training dict's
    `config` (dict) and `arch` (str) where present (tools/train.py writes both), else {}."""
    obj = load_checkpoint_dict(path, unsafe_pickle)
    sd = None
    if _is_tensor_dict(obj):
        sd = obj
    elif isinstance(obj, dict):
        for key in WRAPPER_KEYS:
            if _is_tensor_dict(obj.get(key)):
                sd = obj[key]
                break
    if sd is None:
        kind = type(obj).__name__
        keys = ", ".join(str(k) for k in list(obj)[:8]) if isinstance(obj, dict) else ""
        raise CheckpointError(f"{path}: no state_dict found ({kind}{' with keys ' + keys if keys else ''}; "
                              f"expected tensors at the top level or under one of {', '.join(WRAPPER_KEYS)})")
    if all(k.startswith("module.") for k in sd):
        sd = {k[len("module."):]: v for k, v in sd.items()}
    meta = {}
    if sd is not obj and isinstance(obj, dict):
        if "config" in obj:
            if not isinstance(obj["config"], dict):
                raise CheckpointError(f"{path}: the checkpoint's 'config' entry is a {type(obj['config']).__name__}, "
                                      "expected a dict of config fields")
            meta["config"] = dict(obj["config"])
        if isinstance(obj.get("arch"), str):
            meta["arch"] = obj["arch"]
    return dict(sd), meta


def read_state_dict(path: str, unsafe_pickle: bool = False) -> Dict[str, torch.Tensor]:
    """The model tensors of FILE.pth (see read_checkpoint)."""
    return read_checkpoint(path, unsafe_pickle)[0]


def _shape(sd, key):
    if key not in sd:
        raise CheckpointError(f"cannot infer the config: key '{key}' is missing")
    return tuple(sd[key].shape)


def _count(sd, pattern: str) -> int:
    rx = re.compile(pattern)
    idx = {int(m.group(1)) for k in sd for m in [rx.match(k)] if m}
    return max(idx) + 1 if idx else 0


def infer_hdcnet_config(sd: Dict[str, torch.Tensor], *, smfm: Optional[bool] = None, btmfm: Optional[bool] = None,
                        btmfm_heads: int = 8, mamba_residual: bool = False, smfm_reduction: Optional[int] = None,
                        train_width: int = 320, train_height: int = 240, provenance: str = "") -> HDCNetConfig:
    dim, in_chans, patch, _ = _shape(sd, "encoder.patch_embed.proj.weight")
    depths = [_count(sd, rf"encoder\.layers\.{i}\.blocks\.(\d+)\.") for i in range(4)]
    if _count(sd, r"encoder\.layers\.(\d+)\.") != 4 or 0 in depths:
        raise CheckpointError(f"expected 4 Swin stages with blocks, found block counts {depths}")
    heads, table = [], 0
    for i in range(4):
        rows, h = _shape(sd, f"encoder.layers.{i}.blocks.0.attn.relative_position_bias_table")
        heads.append(h)
        table = rows
    ws = (math.isqrt(table) + 1) // 2
    if (2 * ws - 1) ** 2 != table:
        raise CheckpointError(f"relative_position_bias_table has {table} rows, not (2*ws-1)^2 for any window size")
    mlp_hidden = _shape(sd, "encoder.layers.0.blocks.0.mlp.fc1.weight")[0]
    widths = [_shape(sd, f"resnet.layer{i + 1}.0.conv1.weight")[0] for i in range(4)]
    blocks = [_count(sd, rf"resnet\.layer{i + 1}\.(\d+)\.") for i in range(4)]
    has_smfm = any(k.startswith("smfm.") for k in sd)
    has_btmfm = any(k.startswith("btmfm.") for k in sd)
    for flag, have, name in ((smfm, has_smfm, "smfm"), (btmfm, has_btmfm, "btmfm")):
        if flag is not None and flag != have:
            raise CheckpointError(f"--{'' if flag else 'no-'}{name} was given but the checkpoint "
                                  f"{'has no' if flag else 'has'} '{name}.*' tensors")
    cfg = HDCNetConfig(smfm=has_smfm, btmfm=has_btmfm, in_chans=in_chans, patch_size=patch, embed_dim=dim,
                       depths=depths, num_heads=heads, window_size=ws, mlp_ratio=mlp_hidden // dim,
                       resnet_widths=widths, resnet_blocks=blocks,
                       decoder_width=_shape(sd, "decoder.up1.up_net.0.weight")[1],
                       head_width=_shape(sd, "decoder.up4.up_net.0.weight")[1], btmfm_heads=btmfm_heads,
                       mamba_residual=mamba_residual, train_width=train_width, train_height=train_height,
                       provenance=provenance)
    c4 = dim * 8
    cfg.mamba_dt_rank = HDCNetConfig.default_dt_rank(c4)
    prefix = "smfm.0.rgb" if has_smfm else ("btmfm.smfm.rgb" if has_btmfm else None)
    if prefix is not None:
        c = dim if has_smfm else c4
        cfg.smfm_branches = _count(sd, rf"{re.escape(prefix)}\.branches\.(\d+)\.")
        hidden = _shape(sd, f"{prefix}.branches.0.weight")[0]
        cfg.smfm_reduction = smfm_reduction if smfm_reduction is not None else max(1, c // hidden)
    elif smfm_reduction is not None:
        cfg.smfm_reduction = smfm_reduction
    if has_btmfm:
        cfg.btmfm_mlp_ratio = _shape(sd, "btmfm.mlp.fc1.weight")[0] // c4
        inner, cfg.mamba_d_state = _shape(sd, "btmfm.mamba.A_log")
        cfg.mamba_expand = inner // c4
        cfg.mamba_d_conv = _shape(sd, "btmfm.mamba.conv1d.weight")[2]
        cfg.mamba_dt_rank = _shape(sd, "btmfm.mamba.dt_proj.weight")[1]
    try:
        cfg.validate()
    except ConfigError as e:
        raise CheckpointError(f"inferred config is invalid: {e}") from e
    return cfg


def infer_dfnet_config(sd: Dict[str, torch.Tensor], *, train_width: int = 320, train_height: int = 240,
                       provenance: str = "") -> DFNetConfig:
    hidden, in_ch, _, _ = _shape(sd, "first.0.weight")
    k = _shape(sd, "dense1s.layers.0.3.weight")[0]
    L = _count(sd, r"dense1s\.layers\.(\d+)\.")
    cfg = DFNetConfig(in_channels=in_ch, hidden=hidden, L=L, k=k, train_width=train_width,
                      train_height=train_height, provenance=provenance)
    cfg.validate()
    return cfg


def _fmt(keys, limit=6):
    keys = list(keys)
    shown = ", ".join(keys[:limit])
    return shown + (f" (+{len(keys) - limit} more)" if len(keys) > limit else "")


def load_strict(model: torch.nn.Module, sd: Dict[str, torch.Tensor], what: str) -> None:
    """Load every tensor the model needs, refusing (one line naming the keys) anything else.
    num_batches_tracked and relative_position_index may be absent (the latter is recomputed, and
    where present must equal the recomputed index)."""
    want = model.state_dict()
    missing = [k for k in want if k not in sd and not k.endswith(OPTIONAL_SUFFIXES)]
    unexpected = [k for k in sd if k not in want]
    shaped = [f"{k} {tuple(sd[k].shape)} vs expected {tuple(want[k].shape)}" for k in want
              if k in sd and tuple(sd[k].shape) != tuple(want[k].shape)]
    problems = []
    if missing:
        problems.append(f"missing keys: {_fmt(missing)}")
    if unexpected:
        problems.append(f"unexpected keys: {_fmt(unexpected)}")
    if shaped:
        problems.append(f"mis-shaped: {_fmt(shaped, 3)}")
    if problems:
        raise CheckpointError(f"{what} does not match the {type(model).__name__} module: " + "; ".join(problems))
    for k, v in sd.items():
        if not (v.is_floating_point() or k.endswith(OPTIONAL_SUFFIXES)):
            raise CheckpointError(f"{what}: tensor {k} has dtype {v.dtype}, expected floating point")
        if k.endswith("relative_position_index"):
            ws = int(math.isqrt(v.shape[0]))
            if not torch.equal(v.to(torch.int64), relative_position_index(ws)):
                raise CheckpointError(f"{what}: {k} differs from the standard Swin relative position index")
        elif v.is_floating_point() and not torch.isfinite(v).all():
            raise CheckpointError(f"{what}: tensor {k} holds NaN or Inf values")
    full = dict(want)
    full.update({k: v for k, v in sd.items() if k in want})
    model.load_state_dict(full, strict=True)


# Fields a saved config may set that the tensor shapes do not determine.
NOT_IN_SHAPES = {"hdcnet": ("btmfm_heads", "mamba_residual", "smfm_reduction", "train_width", "train_height"),
                 "dfnet": ("train_width", "train_height")}


def merge_saved_config(arch: str, saved: dict, opts: dict, what: str) -> dict:
    """Options for model_from_state_dict given a checkpoint's saved `config`: the fields shapes do
    not determine come from the saved config unless given explicitly (None = not given), and an
    explicit value that contradicts the saved one is refused."""
    family = "dfnet" if arch == "dfnet" else "hdcnet"
    out = dict(opts)
    for key in NOT_IN_SHAPES[family]:
        if key not in saved:
            continue
        if out.get(key) is not None and out[key] != saved[key]:
            raise CheckpointError(f"{what}: --{key.replace('_', '-')} {out[key]} contradicts the checkpoint's "
                                  f"saved config ({key} = {saved[key]})")
        out[key] = saved[key]
    if out.get("provenance") is None and saved.get("provenance"):
        out["provenance"] = saved["provenance"]
    return out


def check_saved_config(cfg, saved: dict, what: str):
    """The config to write: the saved one (authoritative, bn_eps included), after checking that
    every field the shapes determine agrees with it."""
    inferred = cfg.to_dict()
    cls = type(cfg)
    try:
        merged = cls.from_dict({**inferred, **{k: v for k, v in saved.items() if k != "provenance"},
                                "provenance": inferred["provenance"]})
    except (ConfigError, TypeError) as e:
        raise CheckpointError(f"{what}: the checkpoint's saved config is invalid: {e}") from e
    skip = {"bn_eps", "provenance"}
    if isinstance(cfg, HDCNetConfig):
        # Fields of a module the model does not have are not in any tensor shape.
        if not cfg.btmfm:
            skip |= {k for k in inferred if k.startswith(("btmfm_", "mamba_"))}
        if not (cfg.smfm or cfg.btmfm):
            skip |= {"smfm_reduction", "smfm_branches"}
    bad = [f"{k} {saved[k]!r} vs {inferred[k]!r} from the tensors" for k in inferred
           if k in saved and k not in skip and _norm(saved[k]) != _norm(inferred[k])]
    if bad:
        raise CheckpointError(f"{what}: the saved config contradicts the tensor shapes: " + "; ".join(bad[:3]))
    return merged


def _norm(v):
    return list(v) if isinstance(v, tuple) else v


def model_from_state_dict(arch: str, sd: Dict[str, torch.Tensor], what: str, saved_config: Optional[dict] = None,
                          **opts):
    """(model in eval mode, its config with bn_eps) for arch in tdcnet|hdcnet|dfnet. With
    saved_config (a training checkpoint's `config`), fields the shapes do not determine come from
    it and its bn_eps are applied; it must agree with the shapes elsewhere."""
    if saved_config is not None:
        opts = merge_saved_config(arch, saved_config, opts, what)
    opts = {k: v for k, v in opts.items() if v is not None or k in ("smfm", "btmfm", "smfm_reduction")}
    if arch == "dfnet":
        cfg = infer_dfnet_config(sd, **{k: v for k, v in opts.items() if k in ("train_width", "train_height",
                                                                               "provenance")})
        model = DFNet(cfg)
    elif arch in ("tdcnet", "hdcnet"):
        if arch == "tdcnet":
            if opts.get("smfm") or opts.get("btmfm"):
                raise CheckpointError("arch tdcnet has neither SMFM nor BTMFM; use --arch hdcnet")
            for name in ("smfm", "btmfm"):
                extra = [k for k in sd if k.startswith(name + ".")]
                if extra:
                    raise CheckpointError(f"{what}: arch tdcnet, but the checkpoint has {name}.* tensors "
                                          f"({_fmt(extra, 2)}); use --arch hdcnet")
            opts = dict(opts, smfm=False, btmfm=False)
        cfg = infer_hdcnet_config(sd, **opts)
        model = HDCNet(cfg)
    else:
        raise CheckpointError(f"unknown arch '{arch}' (expected tdcnet, hdcnet or dfnet)")
    if saved_config is not None:
        cfg = check_saved_config(cfg, saved_config, what)
        if cfg.bn_eps:
            try:
                model = type(model)(cfg)
            except ConfigError as e:
                raise CheckpointError(f"{what}: the saved config's bn_eps does not fit the model: {e}") from e
    load_strict(model, sd, what)
    return model.eval(), model.config_with_eps()
