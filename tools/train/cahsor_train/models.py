"""The study's models, built from the networks of cahsor_nets (the ones the C++ path runs).

Representations (what the heads see besides the command):
    V    ψV  = l2(VisionEncoder(patch))                         512
    I    ψI  = InertiaEncoder(accel, gyro)  (L2 inside)         512
    VS   ψVS = VisionSpeedEncoder(patch, speed)  (L2 inside)    512
    VI   [ψV ‖ ψI]                                              1024
    IS   [ψI ‖ l2(SpeedEncoder(speed))]                         1024
    VSI  [ψVS ‖ ψI]                                             1024

TRON trains CahsorNets' own vs, inertia and projector (so the shipped file is that model);
STERLING trains a vision encoder without speed, the same inertia encoder and a projector of the
same size with VICReg (STERLING's coefficients). End-to-end variants train an Encoders module and
the heads together from the head loss.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from cahsor_nets.nets import (CMD_FEATURES, InertiaEncoder, KinodynamicHeads, Projector, SpeedEncoder,
                              VisionEncoder, VisionSpeedEncoder, command_features)

REPS = {"V": 512, "I": 512, "VS": 512, "VI": 1024, "IS": 1024, "VSI": 1024}
# The paper's weights of the per-head losses (the original train.py; Table 2's "combined" is
# this sum): roll 0.4, sliding 0.3, bumpiness 0.4. Head order here is sliding, roll, bumpiness.
HEAD_WEIGHTS = (0.3, 0.4, 0.4)


class Encoders(nn.Module):
    """The encoders one representation needs, with their normalisation buffers."""

    def __init__(self, rep: str):
        super().__init__()
        if rep not in REPS:
            raise ValueError(f"unknown representation {rep!r}, expected one of {sorted(REPS)}")
        self.rep = rep
        self.vs = VisionSpeedEncoder() if "VS" in rep else None
        self.vision = VisionEncoder() if rep in ("V", "VI") else None
        self.speed = SpeedEncoder() if rep == "IS" else None
        self.inertia = InertiaEncoder() if "I" in rep else None

    @property
    def dim(self) -> int:
        return REPS[self.rep]

    def vision_module(self) -> nn.Module | None:
        return self.vs.vision if self.vs is not None else self.vision

    def set_statistics(self, stats: dict) -> None:
        with torch.no_grad():
            sp = self.vs.speed if self.vs is not None else self.speed
            if sp is not None:
                sp.input_mean.copy_(torch.as_tensor(stats["speed_mean"]))
                sp.input_std.copy_(torch.as_tensor(stats["speed_std"]))
            if self.inertia is not None:
                for s in ("accel", "gyro"):
                    getattr(self.inertia, f"{s}_mean").copy_(torch.as_tensor(stats[f"{s}_mean"]))
                    getattr(self.inertia, f"{s}_std").copy_(torch.as_tensor(stats[f"{s}_std"]))

    def forward(self, patch, speed, accel, gyro) -> torch.Tensor:
        parts = []
        if self.vs is not None:
            parts.append(self.vs(patch, speed))
        if self.vision is not None:
            parts.append(F.normalize(self.vision(patch), dim=-1))
        if self.inertia is not None:
            parts.append(self.inertia(accel, gyro))
        if self.speed is not None:
            parts.append(F.normalize(self.speed(speed), dim=-1))
        return parts[0] if len(parts) == 1 else torch.cat(parts, dim=-1)


class CommandHeads(nn.Module):
    """The commands-only baseline: the heads' MLPs (256, 64, 1) on the standardised command
    features alone, no representation."""

    def __init__(self):
        super().__init__()
        self.register_buffer("cmd_mean", torch.zeros(CMD_FEATURES))
        self.register_buffer("cmd_std", torch.ones(CMD_FEATURES))
        self.register_buffer("label_mean", torch.zeros(3))
        self.register_buffer("label_std", torch.ones(3))
        self.mlps = nn.ModuleList(nn.Sequential(nn.Linear(CMD_FEATURES, 256), nn.LeakyReLU(0.01),
                                                nn.Linear(256, 64), nn.LeakyReLU(0.01),
                                                nn.Linear(64, 1)) for _ in range(3))

    def forward_z(self, rep, cmd):
        c = (command_features(cmd) - self.cmd_mean) / self.cmd_std
        return torch.cat([m(c) for m in self.mlps], dim=-1)


def install_head_statistics(heads: nn.Module, stats: dict) -> None:
    with torch.no_grad():
        for k in ("cmd_mean", "cmd_std", "label_mean", "label_std"):
            getattr(heads, k).copy_(torch.as_tensor(stats[k], dtype=torch.float32))


def make_heads(rep_dim: int | None, stats: dict) -> nn.Module:
    h = CommandHeads() if rep_dim is None else KinodynamicHeads(rep_dim)
    install_head_statistics(h, stats)
    return h


class EndToEnd(nn.Module):
    """Encoders and heads trained together from the head loss."""

    def __init__(self, rep: str, stats: dict):
        super().__init__()
        self.enc = Encoders(rep)
        self.enc.set_statistics(stats)
        self.heads = make_heads(self.enc.dim, stats)

    def forward_z(self, patch, speed, accel, gyro, cmd):
        return self.heads.forward_z(self.enc(patch, speed, accel, gyro), cmd)


class Sterling(nn.Module):
    """STERLING-style pretraining (Karnan et al., CoRL 2023), without speed: a vision encoder and
    an inertia encoder, one shared projector, VICReg."""

    def __init__(self, stats: dict):
        super().__init__()
        self.vision = VisionEncoder()
        self.inertia = InertiaEncoder()
        self.projector = Projector()
        for s in ("accel", "gyro"):
            with torch.no_grad():
                getattr(self.inertia, f"{s}_mean").copy_(torch.as_tensor(stats[f"{s}_mean"]))
                getattr(self.inertia, f"{s}_std").copy_(torch.as_tensor(stats[f"{s}_std"]))

    def encoders(self) -> Encoders:
        """The frozen representation modules as an Encoders("VI") (V alone: its first half)."""
        e = Encoders("VI")
        e.vision.load_state_dict(self.vision.state_dict())
        e.inertia.load_state_dict(self.inertia.state_dict())
        return e


def vicreg(z1: torch.Tensor, z2: torch.Tensor, sim: float = 25.0, std: float = 25.0,
           cov: float = 1.0) -> torch.Tensor:
    """VICReg as STERLING's code has it: 25·MSE(z1, z2) + 25·(std term of z1 + of z2, not halved)
    + 1·(covariance term of z1 + of z2), std term mean(relu(1 − sqrt(var + 1e-4))), covariance
    term Σ offdiag(C)² / D with the unbiased covariance."""
    n, d = z1.shape
    inv = F.mse_loss(z1, z2)
    a = z1 - z1.mean(0)
    b = z2 - z2.mean(0)
    std_term = (F.relu(1 - torch.sqrt(a.var(0) + 1e-4)).mean()
                + F.relu(1 - torch.sqrt(b.var(0) + 1e-4)).mean())
    ca = (a.T @ a) / (n - 1)
    cb = (b.T @ b) / (n - 1)
    off = lambda c: c.square().sum() - torch.diagonal(c).square().sum()  # noqa: E731
    cov_term = off(ca) / d + off(cb) / d
    return sim * inv + std * std_term + cov * cov_term


def sterling_loss(zv1, zv2, zi) -> torch.Tensor:
    """0.5·VIC(v1, v2) + 0.5·(0.5·VIC(v1, i) + 0.5·VIC(v2, i)) (l1_coeff 0.5, symmetric)."""
    return 0.5 * vicreg(zv1, zv2) + 0.5 * (0.5 * vicreg(zv1, zi) + 0.5 * vicreg(zv2, zi))


def to_channels_last(m: nn.Module) -> nn.Module:
    """Convolutions in channels-last run 2-3x faster with oneDNN on this CPU; the state_dict is
    converted back (contiguous) before anything is saved."""
    return m.to(memory_format=torch.channels_last)


def contiguous_state(m: nn.Module) -> dict:
    return {k: v.detach().clone().contiguous() for k, v in m.state_dict().items()}
