"""The reference training loop: HDCNet/TDCNet on TransCG- or ClearGrasp-layout data.

Deterministic on CPU for a seed: the weights are initialised after torch.manual_seed(seed), the
only other randomness is the sample order, drawn per epoch from a generator seeded with
(seed, epoch), and the learning rate is a pure function of the step. So a run resumed from its
checkpoint continues exactly as the uninterrupted run would (same order, same rates).

Checkpoint (CKPT_DIR/last.pth, written atomically after every epoch, every --save-every steps
and when --max-steps stops the run) is a dict with plain values only:
  model_state_dict, optimizer_state_dict, epoch (completed epochs), epoch_step (steps done in
  the next, unfinished epoch), step (total), arch, config (HDCNetConfig as a dict, with bn_eps),
  args (the command's options), losses (per-epoch means so far).
tools/convert_checkpoint.py reads the config from it (reduced widths included).
"""
from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from typing import Dict, List, Optional

import torch

from hdc_models.config import HDCNetConfig
from hdc_models.hdcnet import HDCNet

from .data import FrameCache, InputOptions, collate, dataset_samples
from .loss import training_loss
from .validation import load_module, validate

CHECKPOINT_NAME = "last.pth"


class TrainError(RuntimeError):
    """A training run that cannot start or continue (message says why)."""


def build_config(arch: str, smfm: bool, btmfm: bool, base: Optional[dict] = None, **overrides) -> HDCNetConfig:
    """Paper config (or `base`), then the given overrides. A new embed_dim also sets the ResNet
    widths (they must equal the Swin stage widths), the head counts (head width 8 unless given)
    and the Mamba dt rank (ceil(8 * embed_dim / 16)) unless those are given too."""
    cfg = HDCNetConfig.from_dict(dict(base)) if base else HDCNetConfig()
    if arch == "tdcnet":
        if smfm or btmfm:
            raise TrainError("arch tdcnet has neither SMFM nor BTMFM (use --arch hdcnet, or --no-smfm --no-btmfm)")
    elif arch != "hdcnet":
        raise TrainError(f"unknown arch '{arch}' (expected hdcnet or tdcnet)")
    cfg.smfm, cfg.btmfm = bool(smfm), bool(btmfm)
    given = {k: v for k, v in overrides.items() if v is not None}
    for key, value in given.items():
        if not hasattr(cfg, key):
            raise TrainError(f"unknown config field '{key}'")
        setattr(cfg, key, value)
    if "embed_dim" in given:
        dims = cfg.stage_dims()
        if "resnet_widths" not in given:
            cfg.resnet_widths = dims
        if "num_heads" not in given:
            cfg.num_heads = [max(1, d // 8) for d in dims]
        if "mamba_dt_rank" not in given:
            cfg.mamba_dt_rank = HDCNetConfig.default_dt_rank(dims[3])
    cfg.bn_eps = {}
    cfg.validate()
    return cfg


def initialise(model: HDCNet, init_depth: float = 0.8) -> HDCNet:
    """After PyTorch's default init: resnet.fc (1000x512) and encoder.head exist upstream but are
    never used, zeros keep compressed weights files small (they get no gradient, so they stay 0);
    the head ends in a ReLU, a positive output bias (a typical depth, metres) keeps it active at
    the start, so a small model does not begin with a dead, zero-gradient output."""
    with torch.no_grad():
        for name in ("resnet.fc", "encoder.head"):
            module = dict(model.named_modules()).get(name)
            if module is not None:
                for p in module.parameters():
                    p.zero_()
        model.final[3].bias.fill_(init_depth)
    return model


def learning_rate(base: float, schedule: str, step: int, total: int, warmup: int = 0) -> float:
    if warmup > 0 and step < warmup:
        return base * (step + 1) / warmup
    if schedule == "constant":
        return base
    if schedule == "cosine":
        t = min(1.0, (step - warmup) / max(1, total - warmup))
        return base * (0.02 + 0.98 * 0.5 * (1.0 + math.cos(math.pi * t)))
    raise TrainError(f"unknown lr schedule '{schedule}' (expected constant or cosine)")


def save_atomic(obj, path: str) -> None:
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", suffix=".pth", dir=folder)
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    try:
        torch.save(obj, tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def epoch_order(seed: int, epoch: int, n: int) -> List[int]:
    g = torch.Generator()
    g.manual_seed(seed * 1_000_003 + epoch)
    return torch.randperm(n, generator=g).tolist()


def random_crops(seed: int, step: int, batch, size):
    """Crop every example of a batch to size (h, w) at offsets drawn from (seed, step); the
    principal point moves with the crop. An extension for cheap CPU training (off by default):
    the network is convolutional / windowed, so it still runs at the full size afterwards."""
    rgb, depth, gt, mask, k = batch
    h, w = size
    H, W = depth.shape[1:]
    if h > H or w > W:
        raise TrainError(f"--crop {h}x{w} is larger than the training size {H}x{W}")
    g = torch.Generator()
    g.manual_seed(seed * 7_919 + step)
    ys = torch.randint(0, H - h + 1, (depth.shape[0],), generator=g).tolist()
    xs = torch.randint(0, W - w + 1, (depth.shape[0],), generator=g).tolist()
    k = k.clone()
    k[:, 2] -= torch.tensor(xs, dtype=k.dtype)
    k[:, 3] -= torch.tensor(ys, dtype=k.dtype)

    def cut(t):
        return torch.stack([t[i, ..., y:y + h, x:x + w] for i, (y, x) in enumerate(zip(ys, xs))])

    return cut(rgb), cut(depth), cut(gt), cut(mask), k


def _log(msg: str) -> None:
    print(msg, flush=True)


# Options that may change between a run and its resumption (the rest must match).
RESUMABLE_CHANGES = {"epochs", "max_steps", "resume", "save_every", "log_every", "device", "threads", "cache_frames",
                     "root", "out", "val_split", "val_every", "val_frames", "val_out"}


def train(opts: Dict) -> Dict:
    """Run (or resume) training; returns the final checkpoint dict. `opts` holds the train.py
    options (see tools/train.py)."""
    from hdc_models.checkpoint import load_checkpoint_dict

    if opts.get("threads"):
        torch.set_num_threads(int(opts["threads"]))
    device = torch.device(opts["device"])
    if device.type == "cuda" and not torch.cuda.is_available():
        raise TrainError("--device cuda, but no CUDA device is available")
    out_dir = opts["out"]
    ckpt_path = os.path.join(out_dir, CHECKPOINT_NAME)

    base = None
    if opts.get("config_json"):
        text = opts["config_json"]
        if os.path.isfile(text):
            with open(text, "r", encoding="utf-8") as f:
                text = f.read()
        try:
            base = json.loads(text)
        except ValueError as e:
            raise TrainError(f"--config-json: not a JSON object: {e}") from None
        base.pop("bn_eps", None)
    cfg = build_config(opts["arch"], opts["smfm"], opts["btmfm"], base,
                       **{k: opts.get(k) for k in ("embed_dim", "depths", "num_heads", "resnet_widths",
                                                   "resnet_blocks", "decoder_width", "head_width", "window_size",
                                                   "mlp_ratio", "btmfm_heads", "mamba_dt_rank",
                                                   "mamba_residual")})
    cfg.train_width, cfg.train_height = int(opts["width"]), int(opts["height"])
    cfg.provenance = opts.get("provenance") or (
        f"trained by hdc-eval tools/train.py on {opts['dataset']} data at {opts['root']} "
        f"(split {opts['split']}, seed {opts['seed']})")

    resume = None
    if opts.get("resume") and os.path.exists(ckpt_path):
        resume = load_checkpoint_dict(ckpt_path)
        old = resume.get("args", {})
        diffs = [k for k in old if k not in RESUMABLE_CHANGES and old.get(k) != opts.get(k)]
        if diffs:
            raise TrainError(f"{ckpt_path}: cannot resume with different options: "
                             + ", ".join(f"{k} {old.get(k)!r} -> {opts.get(k)!r}" for k in diffs[:4])
                             + " (use another --out, or the same options)")
        cfg = HDCNetConfig.from_dict(resume["config"])
        cfg.bn_eps = {}

    torch.manual_seed(int(opts["seed"]))
    model = initialise(HDCNet(cfg), float(opts.get("init_depth", 0.8))).to(device)
    optimizer = torch.optim.AdamW(model.parameters(), lr=float(opts["lr"]), weight_decay=float(opts["weight_decay"]))
    epoch, epoch_step, step, history = 0, 0, 0, []
    if resume is not None:
        model.load_state_dict(resume["model_state_dict"])
        optimizer.load_state_dict(resume["optimizer_state_dict"])
        epoch, epoch_step, step = int(resume["epoch"]), int(resume["epoch_step"]), int(resume["step"])
        history = list(resume.get("losses", []))
        _log(f"resumed from {ckpt_path}: epoch {epoch}, step {step}")

    in_opts = InputOptions(width=cfg.train_width, height=cfg.train_height, depth_min=float(opts["depth_min"]),
                           depth_max=float(opts["depth_max"]), clamp_max=bool(opts.get("clamp_max")))
    samples = dataset_samples(opts["dataset"], opts["root"], opts["split"], opts.get("camera", "both"))
    data = FrameCache(samples, in_opts, max_cached=int(opts.get("cache_frames", 256)))
    n, batch = len(data), int(opts["batch_size"])
    steps_per_epoch = math.ceil(n / batch)
    epochs = int(opts["epochs"])
    total = epochs * steps_per_epoch
    max_steps = opts.get("max_steps") or None
    n_params = sum(p.numel() for p in model.parameters())
    _log(f"training {opts['arch']} (smfm {int(cfg.smfm)}, btmfm {int(cfg.btmfm)}, {n_params} parameters) on "
         f"{n} frames of {opts['root']} ({opts['dataset']}, split {opts['split']}), batch {batch}, "
         f"{steps_per_epoch} steps/epoch, {epochs} epochs, device {device}")

    def checkpoint() -> Dict:
        return {"model_state_dict": model.state_dict(), "optimizer_state_dict": optimizer.state_dict(),
                "epoch": epoch, "epoch_step": epoch_step, "step": step, "arch": opts["arch"],
                "config": model.config_with_eps().to_dict(), "args": dict(opts), "losses": history}

    hdc_eval = load_module() if opts.get("val_split") else None
    if opts.get("val_split") and hdc_eval is None:
        _log("validation skipped: the hdc_eval module is not importable (build it and set "
             "PYTHONPATH=build/python)")

    model.train()
    stopped = False
    while epoch < epochs and not stopped:
        order = epoch_order(int(opts["seed"]), epoch, n)
        sums: Dict[str, float] = {}
        count = 0
        t0 = time.time()
        while epoch_step < steps_per_epoch:
            if max_steps is not None and step >= int(max_steps):
                stopped = True
                break
            idx = order[epoch_step * batch:(epoch_step + 1) * batch]
            batch_data = collate([data[i] for i in idx])
            if opts.get("crop"):
                batch_data = random_crops(int(opts["seed"]), step, batch_data, opts["crop"])
            rgb, depth, gt, mask, k = (t.to(device) for t in batch_data)
            lr = learning_rate(float(opts["lr"]), opts["lr_schedule"], step, total, int(opts.get("warmup", 0)))
            for group in optimizer.param_groups:
                group["lr"] = lr
            pred = model(rgb, depth)
            losses = training_loss(pred, gt, mask, k, float(opts["normal_weight"]),
                                   float(opts.get("whole_image_weight", 0.0)))
            if not torch.isfinite(losses["loss"]):
                raise TrainError(f"loss is {float(losses['loss'])} at step {step} (epoch {epoch}); lower --lr")
            optimizer.zero_grad(set_to_none=True)
            losses["loss"].backward()
            optimizer.step()
            step += 1
            epoch_step += 1
            count += 1
            for key, v in losses.items():
                sums[key] = sums.get(key, 0.0) + float(v)
            every = int(opts.get("log_every", 10))
            if every > 0 and (epoch_step % every == 0 or epoch_step == steps_per_epoch):
                _log(f"epoch {epoch + 1}/{epochs} step {epoch_step}/{steps_per_epoch} (total {step}) "
                     + " ".join(f"{key} {v:.6g}" for key, v in ((key, float(v)) for key, v in losses.items()))
                     + f" lr {lr:.3g} {(time.time() - t0) / count:.2f} s/step")
            if opts.get("save_every") and step % int(opts["save_every"]) == 0 and epoch_step < steps_per_epoch:
                save_atomic(checkpoint(), ckpt_path)
        if epoch_step >= steps_per_epoch:
            means = {key: v / max(1, count) for key, v in sums.items()}
            history.append({"epoch": epoch + 1, **means})
            epoch += 1
            epoch_step = 0
            _log(f"epoch {epoch}/{epochs} done: " + " ".join(f"mean {k} {v:.6g}" for k, v in means.items())
                 + f" ({time.time() - t0:.1f} s)")
            every = int(opts.get("val_every") or 1)
            if hdc_eval is not None and (epoch % every == 0 or epoch == epochs):
                metrics = validate(hdc_eval, model, opts, device, epoch, opts.get("val_out"))
                history[-1]["validation"] = metrics
                _log(f"epoch {epoch}/{epochs} validation ({opts['val_split']}): "
                     + " ".join(f"{k} {metrics[k]:.6g}" if metrics and metrics[k] is not None else f"{k} -"
                                for k in ("rmse", "rel", "mae", "d105", "d110", "d125")))
        save_atomic(checkpoint(), ckpt_path)
    _log(f"checkpoint {ckpt_path} (epoch {epoch}, step {step})")
    return checkpoint()


def main_error(msg: str) -> int:
    print(f"train: error: {msg}", file=sys.stderr)
    return 1
