"""The training loops of the study: self-supervised pretraining (TRON, STERLING), heads on frozen
representations, end-to-end training, and the encoding of a split. Every loop runs unchanged on
one process or under torchrun (dist.py: each rank trains on its shard with batch / world; the
selection by validation loss is the same on every rank)."""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn
from torch.nn.parallel import DistributedDataParallel as DDP

from cahsor_nets.nets import CahsorNets, tron_loss

from . import augment as aug
from .dist import Dist
from .models import HEAD_WEIGHTS, EndToEnd, Sterling, contiguous_state, make_heads, sterling_loss, \
    to_channels_last
from .progress import Bar
from .tensors import Split, epoch_batches, patch_batch, random_views, z_labels


@dataclass
class Hyper:
    epochs: int
    batch: int
    lr: float
    weight_decay: float
    amsgrad: bool = False
    clip: float = 0.0      # gradient-norm clip, 0 = off
    augment: float = 1.0   # augmentation strength (0 = none)


@dataclass
class Result:
    state: dict            # best epoch's state_dict (contiguous tensors)
    history: dict          # per epoch: train loss, val loss(es), seconds
    best_epoch: int
    seconds: float


def _wrap(module: nn.Module, d: Dist) -> nn.Module:
    module.to(d.device)
    if not d.enabled:
        return module
    if d.backend == "nccl":
        module = nn.SyncBatchNorm.convert_sync_batchnorm(module)
    return DDP(module, device_ids=[d.device.index] if d.device.type == "cuda" else None)


def _optimizer(params, hp: Hyper) -> torch.optim.Optimizer:
    return torch.optim.AdamW(params, lr=hp.lr, weight_decay=hp.weight_decay, amsgrad=hp.amsgrad)


def _step(opt, loss, params, hp: Hyper) -> None:
    opt.zero_grad(set_to_none=True)
    loss.backward()
    if hp.clip > 0:
        torch.nn.utils.clip_grad_norm_(params, hp.clip)
    opt.step()


def _local_batch(hp: Hyper, d: Dist) -> int:
    if hp.batch % d.world:
        raise ValueError(f"batch {hp.batch} is not a multiple of the {d.world} processes")
    return hp.batch // d.world


def weighted_mse(z: torch.Tensor, y: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(Σ_h w_h·MSE_h, per-head MSE [3]) in normalised label space."""
    per = (z - y).square().mean(0)
    w = torch.tensor(HEAD_WEIGHTS, dtype=z.dtype, device=z.device)
    return (per * w).sum(), per.detach()


# ---------------------------------------------------------------- self-supervised pretraining
class TronSSL(nn.Module):
    """What TRON trains of CahsorNets: the vision-speed encoder, the inertia encoder and the
    shared projector (the heads are not part of it)."""

    def __init__(self, net: CahsorNets):
        super().__init__()
        self.vs, self.inertia, self.projector = net.vs, net.inertia, net.projector

    def forward(self, p1, p2, speed, accel, gyro):
        return (self.projector(self.vs(p1, speed)), self.projector(self.vs(p2, speed)),
                self.projector(self.inertia(accel, gyro)))


class SterlingSSL(nn.Module):
    def __init__(self, net: Sterling):
        super().__init__()
        self.vision, self.inertia, self.projector = net.vision, net.inertia, net.projector

    def forward(self, p1, p2, speed, accel, gyro):
        return (self.projector(F.normalize(self.vision(p1), dim=-1)),
                self.projector(F.normalize(self.vision(p2), dim=-1)),
                self.projector(self.inertia(accel, gyro)))


def _ssl_loss(method: str, z1, z2, zi, d: Dist):
    z1, z2, zi = d.gather(z1), d.gather(z2), d.gather(zi)
    return tron_loss(z1, z2, zi) if method == "tron" else sterling_loss(z1, z2, zi)


def _ssl_val(method, core: nn.Module, val: Split, batch: int, d: Dist) -> float:
    """Mean loss over whole val batches (views 0 and 1, no augmentation, eval mode); the batches
    are dealt round robin to the ranks and the sums all-reduced."""
    two = torch.nonzero(val.views >= 2).flatten()
    nb = len(two) // batch
    if nb == 0:
        return float("nan")
    core.eval()
    tot = torch.zeros(2, dtype=torch.float64)
    with torch.no_grad():
        for k in range(d.rank, nb, d.world):
            idx = two[k * batch:(k + 1) * batch]
            p1 = patch_batch(val, idx, torch.zeros_like(idx)).to(d.device)
            p2 = patch_batch(val, idx, torch.ones_like(idx)).to(d.device)
            z1, z2, zi = core(p1, p2, val.speed[idx].to(d.device), val.accel[idx].to(d.device),
                              val.gyro[idx].to(d.device))
            loss = tron_loss(z1, z2, zi) if method == "tron" else sterling_loss(z1, z2, zi)
            tot += torch.tensor([float(loss), 1.0], dtype=torch.float64)
    tot = d.all_sum(tot)
    return float(tot[0] / tot[1])


def train_ssl(method: str, train: Split, val: Split, stats: dict, hp: Hyper, d: Dist, seed: int,
              progress: bool = True) -> tuple[nn.Module, Result]:
    """TRON (Barlow Twins, L = BL(V¹S, V²S) + 0.5·BL(V¹S, I) + 0.5·BL(V²S, I)) or STERLING
    (VICReg, no speed) on pairs of real past views of the same footprint, each augmented. Returns
    the model (CahsorNets or Sterling) at the epoch of lowest validation loss."""
    torch.manual_seed(seed)
    if method == "tron":
        net = CahsorNets()
        net.set_statistics(stats)
        core = TronSSL(net)
    elif method == "sterling":
        net = Sterling(stats)
        core = SterlingSSL(net)
    else:
        raise ValueError(f"unknown self-supervised method {method!r}")
    to_channels_last(core)
    model = _wrap(core, d)
    params = [p for p in core.parameters() if p.requires_grad]
    opt = _optimizer(params, hp)
    lb = _local_batch(hp, d)
    two = torch.nonzero(train.views >= 2).flatten()
    steps = d.all_min(len(two) // lb)
    if steps == 0:
        raise ValueError(f"{method}: no batch of {hp.batch} samples with two views in the training split")
    g = torch.Generator().manual_seed(seed * 1000 + d.rank)
    hist = {"train_loss": [], "val_loss": [], "seconds": []}
    best, best_state, best_epoch = math.inf, None, -1
    t_start = time.monotonic()
    for ep in range(hp.epochs):
        t0 = time.monotonic()
        core.train()
        bar = Bar(f"{method} ssl {ep + 1}/{hp.epochs}", steps, progress and d.main)
        tot = 0.0
        for bidx in epoch_batches(len(two), lb, g, steps):
            idx = two[bidx]
            v1, v2 = random_views(train.views[idx], g, distinct=2)
            p1 = aug.augment(patch_batch(train, idx, v1), g, hp.augment)
            p2 = aug.augment(patch_batch(train, idx, v2), g, hp.augment)
            p1 = p1.contiguous(memory_format=torch.channels_last).to(d.device)
            p2 = p2.contiguous(memory_format=torch.channels_last).to(d.device)
            z1, z2, zi = model(p1, p2, train.speed[idx].to(d.device), train.accel[idx].to(d.device),
                               train.gyro[idx].to(d.device))
            loss = _ssl_loss(method, z1, z2, zi, d)
            _step(opt, loss, params, hp)
            tot += float(loss)
            bar.update(1, f"loss {float(loss):.1f}")
        vl = _ssl_val(method, core, val, hp.batch, d)
        hist["train_loss"].append(tot / steps)
        hist["val_loss"].append(vl)
        hist["seconds"].append(time.monotonic() - t0)
        bar.close(f"train {tot / steps:.1f} val {vl:.1f}")
        if vl < best or best_state is None:
            best, best_state, best_epoch = vl, contiguous_state(net), ep
    net.load_state_dict(best_state)
    net.to(memory_format=torch.contiguous_format)
    return net.eval(), Result(best_state, hist, best_epoch, time.monotonic() - t_start)


# ---------------------------------------------------------------- encoding a split
def encode(fn, split: Split, per_view: bool, batch: int, d: Dist, needs_patch: bool = True,
           label: str = "encode", progress: bool = True) -> torch.Tensor:
    """fn(patch, speed, accel, gyro) -> [B, R] over the split, in eval mode, no gradients:
    [N, V, R] for every view slot (slots beyond a sample's views are zeros) when per_view, else
    [N, R] of view 0. Every rank encodes the whole split (the frozen encoders are the same)."""
    n = len(split)
    V = split.patches.shape[1] if (per_view and needs_patch) else 1
    out = None
    bar = Bar(label, math.ceil(n / batch) * V, progress and d.main)
    with torch.no_grad():
        for v in range(V):
            for s in range(0, n, batch):
                idx = torch.arange(s, min(n, s + batch))
                present = split.views[idx] > v
                if v > 0 and not bool(present.any()):
                    bar.update(1)
                    continue
                p = patch_batch(split, idx, torch.full_like(idx, v)).to(d.device) if needs_patch else None
                r = fn(p, split.speed[idx].to(d.device), split.accel[idx].to(d.device),
                       split.gyro[idx].to(d.device)).float().cpu()
                if out is None:
                    out = torch.zeros((n, V, r.shape[1]) if per_view else (n, r.shape[1]))
                if per_view:
                    out[idx, v] = r * present[:, None]
                else:
                    out[idx] = r
                bar.update(1)
    bar.close()
    return out


# ---------------------------------------------------------------- heads
class HeadsNet(nn.Module):
    def __init__(self, heads: nn.Module):
        super().__init__()
        self.heads = heads

    def forward(self, rep, cmd):
        return self.heads.forward_z(rep, cmd)


def predict_heads(heads: nn.Module, rep: torch.Tensor | None, cmd: torch.Tensor,
                  batch: int = 4096) -> torch.Tensor:
    heads.eval()
    out = []
    with torch.no_grad():
        for s in range(0, cmd.shape[0], batch):
            r = None if rep is None else rep[s:s + batch]
            out.append(heads.forward_z(r, cmd[s:s + batch]))
    return torch.cat(out) if out else torch.zeros(0, 3)


def _head_loss_setup(train: Split, val: Split, stats: dict, hp: Hyper, d: Dist, seed: int,
                     label: str):
    """What every head-loss loop needs: local batch, sample count, steps per epoch (the same on
    every rank), standardised labels of both splits, this rank's batch generator."""
    lb = _local_batch(hp, d)
    n = len(train)
    steps = d.all_min(n // lb)
    if steps == 0:
        raise ValueError(f"{label}: fewer than {lb} training samples")
    g = torch.Generator().manual_seed(seed * 1000 + d.rank)
    return lb, n, steps, z_labels(train.labels, stats), z_labels(val.labels, stats), g


def _record_epoch(hist: dict, train_loss: float, vl: torch.Tensor, per: torch.Tensor,
                  seconds: float) -> None:
    hist["train_loss"].append(train_loss)
    hist["val_loss"].append(float(vl))
    hist["val_per_head"].append(per.tolist())
    hist["seconds"].append(seconds)


def train_heads(rep_dim: int | None, rep_train: torch.Tensor | None, views: torch.Tensor,
                train: Split, rep_val: torch.Tensor | None, val: Split, stats: dict, hp: Hyper,
                d: Dist, seed: int, label: str, progress: bool = True) -> tuple[nn.Module, Result]:
    """The three heads on a frozen representation: rep_train [N, V, R] (a random view of each
    sample per step; `views` says how many each has) or [N, 1, R]; rep None: commands only.
    Loss Σ_h w_h·MSE_h on standardised labels; the epoch of lowest validation loss (view 0) is
    kept."""
    torch.manual_seed(seed)
    heads = make_heads(rep_dim, stats)
    model = _wrap(HeadsNet(heads), d)
    params = list(heads.parameters())
    opt = _optimizer(params, hp)
    lb, n, steps, y, yv, g = _head_loss_setup(train, val, stats, hp, d, seed, label)
    hist = {"train_loss": [], "val_loss": [], "val_per_head": [], "seconds": []}
    best, best_state, best_epoch = math.inf, None, -1
    t_start = time.monotonic()
    bar = Bar(label, hp.epochs, progress and d.main)
    for ep in range(hp.epochs):
        t0 = time.monotonic()
        heads.train()
        tot = 0.0
        for idx in epoch_batches(n, lb, g, steps):
            r = None
            if rep_train is not None:
                vi = random_views(views[idx], g)[0] if rep_train.shape[1] > 1 else torch.zeros_like(idx)
                r = rep_train[idx, vi].to(d.device)
            z = model(r, train.cmd[idx].to(d.device))
            loss, _ = weighted_mse(z, y[idx].to(d.device))
            _step(opt, loss, params, hp)
            tot += float(loss)
        zv = predict_heads(heads, rep_val, val.cmd)
        vl, per = weighted_mse(zv, yv)
        _record_epoch(hist, tot / steps, vl, per, time.monotonic() - t0)
        bar.update(1, f"train {tot / steps:.3f} val {float(vl):.3f}")
        if float(vl) < best or best_state is None:
            best, best_state, best_epoch = float(vl), contiguous_state(heads), ep
    bar.close()
    heads.load_state_dict(best_state)
    return heads.eval(), Result(best_state, hist, best_epoch, time.monotonic() - t_start)


# ---------------------------------------------------------------- end-to-end
class E2ENet(nn.Module):
    def __init__(self, m: EndToEnd):
        super().__init__()
        self.m = m

    def forward(self, patch, speed, accel, gyro, cmd):
        return self.m.forward_z(patch, speed, accel, gyro, cmd)


def predict_e2e(m: EndToEnd, split: Split, batch: int, d: Dist) -> torch.Tensor:
    needs = m.enc.vision_module() is not None
    rep = encode(m.enc, split, False, batch, d, needs_patch=needs, progress=False)
    return predict_heads(m.heads, rep, split.cmd)


def train_e2e(rep: str, train: Split, val: Split, stats: dict, hp: Hyper, d: Dist, seed: int,
              label: str, progress: bool = True) -> tuple[EndToEnd, Result]:
    """Encoders and heads from scratch on the head loss; a random view of each sample per step,
    augmented; the epoch of lowest validation loss (view 0, no augmentation) is kept."""
    torch.manual_seed(seed)
    m = EndToEnd(rep, stats)
    to_channels_last(m)
    needs = m.enc.vision_module() is not None
    model = _wrap(E2ENet(m), d)
    params = list(m.parameters())
    opt = _optimizer(params, hp)
    lb, n, steps, y, yv, g = _head_loss_setup(train, val, stats, hp, d, seed, label)
    hist = {"train_loss": [], "val_loss": [], "val_per_head": [], "seconds": []}
    best, best_state, best_epoch = math.inf, None, -1
    t_start = time.monotonic()
    for ep in range(hp.epochs):
        t0 = time.monotonic()
        m.train()
        bar = Bar(f"{label} {ep + 1}/{hp.epochs}", steps, progress and d.main)
        tot = 0.0
        for idx in epoch_batches(n, lb, g, steps):
            p = None
            if needs:
                vi = random_views(train.views[idx], g)[0]
                p = aug.augment(patch_batch(train, idx, vi), g, hp.augment)
                p = p.contiguous(memory_format=torch.channels_last).to(d.device)
            z = model(p, train.speed[idx].to(d.device), train.accel[idx].to(d.device),
                      train.gyro[idx].to(d.device), train.cmd[idx].to(d.device))
            loss, _ = weighted_mse(z, y[idx].to(d.device))
            _step(opt, loss, params, hp)
            tot += float(loss)
            bar.update(1, f"loss {float(loss):.3f}")
        m.eval()
        zv = predict_e2e(m, val, 256, d)
        vl, per = weighted_mse(zv, yv)
        _record_epoch(hist, tot / steps, vl, per, time.monotonic() - t0)
        bar.close(f"train {tot / steps:.3f} val {float(vl):.3f}")
        if float(vl) < best or best_state is None:
            best, best_state, best_epoch = float(vl), contiguous_state(m), ep
    m.load_state_dict(best_state)
    m.to(memory_format=torch.contiguous_format)
    return m.eval(), Result(best_state, hist, best_epoch, time.monotonic() - t_start)


def clone_module(m: nn.Module) -> nn.Module:
    return copy.deepcopy(m)
