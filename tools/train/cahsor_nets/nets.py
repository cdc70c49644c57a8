"""The CAHSOR networks: the single definition used by training, export and the golden vectors.

Architecture from the paper (Pokhrel et al., "CAHSOR: Competence-Aware High-Speed Off-Road Ground
Navigation in SE(3)", IEEE RA-L 2024) and the authors' code (github.com/AnujPokhrel/CAHSOR:
TRON/model/tron_model.py, model.py); the exact op order and the tensor names are the contract in
models/FORMAT.md.

Deliberate departures from the original code (some of them fix its bugs):
- The kinodynamic heads take the paper's candidate command u_t = (v, ω) (on the Hunter an Ackermann
  steering angle) plus the last three commands actually sent and the change against the last one
  (FORMAT.md §3.6), not the original code's 6-d command history through a command encoder. Roll is
  an angular acceleration: it depends on how fast the command changes, not only on its value.
- The heads normalise the representation and the command separately: a LayerNorm on ψ alone and a
  fixed standardisation of the command features (training mean/std). A LayerNorm over the
  concatenation [ψ ‖ command] let the few unit-scale command entries set its statistics (ψ is
  L2-normalised, its entries are ~1/√R), which gated the representation by the command.
- Each representation has its own head set with the matching input width (VS 512, I 512,
  VSI 1024), so training and deployment cannot disagree on the modality (the original trains VS
  heads and deploys VSI ones, which do not load).
- The TRON loss weights both visual-inertial terms by 0.5 (the paper), not 1.0 and 0.5.
- The Barlow loss standardises each dimension over the batch with an epsilon, so a constant
  dimension does not produce NaN.
- freeze_encoders_() keeps the encoders in eval mode through train() (the original's train() put
  its "frozen" encoders back into train mode).
- Normalisation statistics are buffers of the modules, so every network takes physical inputs and
  the heads return physical outputs; nothing is re-normalised in a loop (the original's MPPI
  z-scores its inputs again at every horizon step).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

FS_HZ = 200.0  # IMU rate
IMU_WINDOW = 400  # 2 s at 200 Hz
PSD_BINS = IMU_WINDOW // 2 + 1  # 201 bins, 0..100 Hz in 0.5 Hz steps
REP = 512
BN_EPS = 1e-5
LN_EPS = 1e-5
LABELS = ("sliding", "roll", "bumpiness")
CMD_HISTORY = 3  # commands actually sent before the candidate, newest first
CMD_RAW = 2 * (1 + CMD_HISTORY)  # (v, δ) of the candidate, then of each history command
CMD_FEATURES = CMD_RAW + 2  # + (Δv, Δδ) of the candidate against the newest history command


def command_features(raw: torch.Tensor) -> torch.Tensor:
    """[..., 8] raw commands (v, δ, v₋₁, δ₋₁, v₋₂, δ₋₂, v₋₃, δ₋₃) -> [..., 10] features: the raw
    values followed by (v − v₋₁, δ − δ₋₁) (FORMAT.md §3.6). Physical units: m/s and rad."""
    if raw.shape[-1] != CMD_RAW:
        raise ValueError(f"command rows need {CMD_RAW} values (candidate + {CMD_HISTORY} history "
                         f"commands), got {raw.shape[-1]}")
    return torch.cat([raw, raw[..., 0:2] - raw[..., 2:4]], dim=-1)


def periodogram_psd(x: torch.Tensor, fs: float = FS_HZ) -> torch.Tensor:
    """scipy.signal.periodogram(x, fs, axis=-2)[1] with every other argument at its default.

    Boxcar window, nfft = N, detrend='constant', one-sided, scaling='density'.
    x: [..., N, axes] (time-major). Returns [..., N//2 + 1, axes] in x's dtype.
    """
    n = x.shape[-2]
    d = x - x.mean(dim=-2, keepdim=True)
    spec = torch.fft.rfft(d, dim=-2)
    p = (spec.real.square() + spec.imag.square()) / (fs * n)
    # One-sided density doubles every bin except DC and, for even N, the Nyquist bin.
    last = p.shape[-2] - 1 if n % 2 == 0 else p.shape[-2]
    weight = torch.ones(p.shape[-2], 1, dtype=p.dtype, device=p.device)
    weight[1:last] = 2.0
    return p * weight


class ConvMishBN(nn.Module):
    """Conv (no bias) -> Mish -> BatchNorm, the order of the original code."""

    def __init__(self, cin: int, cout: int, k: int = 3, stride: int = 1, pad: int = 1):
        super().__init__()
        self.conv = nn.Conv2d(cin, cout, k, stride, pad, bias=False)
        self.bn = nn.BatchNorm2d(cout, eps=BN_EPS)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.bn(F.mish(self.conv(x)))


class SkipBlock(nn.Module):
    """x + CBM2(CBM1(x)), both 3x3 stride 1 padding 1, channel count kept."""

    def __init__(self, c: int):
        super().__init__()
        self.conv1 = nn.Conv2d(c, c, 3, 1, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(c, eps=BN_EPS)
        self.conv2 = nn.Conv2d(c, c, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(c, eps=BN_EPS)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.bn1(F.mish(self.conv1(x)))
        return x + self.bn2(F.mish(self.conv2(h)))


class VisionEncoder(nn.Module):
    """3x64x64 RGB patch in [0, 1] -> 512 (psi_V): 12 convolutions, then Linear(256, 512)."""

    def __init__(self, rep: int = REP):
        super().__init__()
        self.block1 = ConvMishBN(3, 8)
        self.skip1 = SkipBlock(8)
        self.block2 = ConvMishBN(8, 16)
        self.skip2 = SkipBlock(16)
        self.block3 = ConvMishBN(16, 32)
        self.skip3 = SkipBlock(32)
        self.block4 = ConvMishBN(32, 64, k=5, stride=3, pad=1)
        self.skip4 = SkipBlock(64)
        self.fc = nn.Linear(256, rep)

    def stages(self, x: torch.Tensor) -> list[torch.Tensor]:
        """The 8 intermediate maps named stage1..stage8 in FORMAT.md §6."""
        out = []
        x = F.max_pool2d(self.block1(x), 2, 2)
        out.append(x)
        x = self.skip1(x)
        out.append(x)
        x = F.max_pool2d(self.block2(x), 2, 2)
        out.append(x)
        x = self.skip2(x)
        out.append(x)
        x = F.avg_pool2d(self.block3(x), 2, 2)
        out.append(x)
        x = self.skip3(x)
        out.append(x)
        x = self.block4(x)
        out.append(x)
        x = self.skip4(x)
        out.append(x)
        return out

    def trunk(self, x: torch.Tensor) -> torch.Tensor:
        return self.stages(x)[-1].flatten(1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc(self.trunk(x))


class SpeedEncoder(nn.Module):
    """Robot-frame (vx, vy) in m/s -> 512 (psi_S). Normalisation statistics are buffers."""

    def __init__(self, rep: int = REP, hidden: int = 128, dropout: float = 0.3):
        super().__init__()
        self.register_buffer("input_mean", torch.zeros(2))
        self.register_buffer("input_std", torch.ones(2))
        self.fc1 = nn.Linear(2, hidden)
        self.drop = nn.Dropout(dropout)
        self.fc2 = nn.Linear(hidden, rep)

    def forward(self, v: torch.Tensor) -> torch.Tensor:
        n = (v - self.input_mean) / self.input_std
        return self.fc2(self.drop(F.mish(self.fc1(n))))


class VisionSpeedEncoder(nn.Module):
    """(patch, speed) -> psi_VS: [psi_V ‖ psi_S] -> 512 -> Mish -> 512, L2-normalised."""

    def __init__(self, rep: int = REP):
        super().__init__()
        self.vision = VisionEncoder(rep)
        self.speed = SpeedEncoder(rep)
        self.fc1 = nn.Linear(2 * rep, rep)
        self.fc2 = nn.Linear(rep, rep)

    def fuse(self, psi_v: torch.Tensor, psi_s: torch.Tensor) -> torch.Tensor:
        h = torch.cat([psi_v, psi_s], dim=-1)
        return F.normalize(self.fc2(F.mish(self.fc1(h))), dim=-1)

    def forward(self, patch: torch.Tensor, speed: torch.Tensor) -> torch.Tensor:
        return self.fuse(self.vision(patch), self.speed(speed))


class SensorBranch(nn.Module):
    """603 PSD features -> 128 -> Mish -> Dropout -> 256."""

    def __init__(self, hidden: int = 128, out: int = 256, dropout: float = 0.2):
        super().__init__()
        self.fc1 = nn.Linear(3 * PSD_BINS, hidden)
        self.drop = nn.Dropout(dropout)
        self.fc2 = nn.Linear(hidden, out)

    def forward(self, psd: torch.Tensor) -> torch.Tensor:
        return self.fc2(self.drop(F.mish(self.fc1(psd))))


class InertiaEncoder(nn.Module):
    """Raw accel and gyro windows [B, 400, 3] -> psi_I (512, L2-normalised), PSD included."""

    def __init__(self, rep: int = REP):
        super().__init__()
        for s in ("accel", "gyro"):
            self.register_buffer(f"{s}_mean", torch.zeros(3))
            self.register_buffer(f"{s}_std", torch.ones(3))
        self.accel = SensorBranch()
        self.gyro = SensorBranch()
        self.fc1 = nn.Linear(512, rep)
        self.fc2 = nn.Linear(rep, rep)

    def psd_features(self, x: torch.Tensor, mean: torch.Tensor, std: torch.Tensor) -> torch.Tensor:
        """Normalise per axis, periodogram over time, flatten bin-major (index 3k + axis)."""
        return periodogram_psd((x - mean) / std).flatten(-2)

    def forward(self, accel: torch.Tensor, gyro: torch.Tensor) -> torch.Tensor:
        pa = self.psd_features(accel, self.accel_mean, self.accel_std)
        pg = self.psd_features(gyro, self.gyro_mean, self.gyro_std)
        h = torch.cat([self.accel(pa), self.gyro(pg)], dim=-1)
        return F.normalize(self.fc2(F.mish(self.fc1(h))), dim=-1)


class Projector(nn.Module):
    """Barlow Twins projector 512 -> 1024 -> PReLU -> 1024 (training only)."""

    def __init__(self, rep: int = REP, width: int = 1024):
        super().__init__()
        self.fc1 = nn.Linear(rep, width)
        self.prelu = nn.PReLU()
        self.fc2 = nn.Linear(width, width)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.fc2(self.prelu(self.fc1(x)))


def barlow_loss(z1: torch.Tensor, z2: torch.Tensor, gamma: float = 0.0051,
                eps: float = 1e-6) -> torch.Tensor:
    """Paper eq. BL = Σ_i (1 − C_ii)² + γ Σ_{i≠j} C_ij².

    C_ij = Σ_b z1_bi z2_bj / (sqrt(Σ_b z1_bi²) sqrt(Σ_b z2_bj²)) on embeddings mean-centred over
    the batch (as Barlow Twins assumes); eps keeps a constant dimension finite.
    γ = 0.0051 is the original code's value.
    """
    a = z1 - z1.mean(dim=0)
    b = z2 - z2.mean(dim=0)
    a = a / (a.norm(dim=0) + eps)
    b = b / (b.norm(dim=0) + eps)
    c = a.T @ b
    diag = torch.diagonal(c)
    on = (1.0 - diag).square().sum()
    off = c.square().sum() - diag.square().sum()
    return on + gamma * off


def tron_loss(rho_v1s: torch.Tensor, rho_v2s: torch.Tensor, rho_i: torch.Tensor) -> torch.Tensor:
    """L_TRON = BL(V1S, V2S) + 0.5·BL(V1S, I) + 0.5·BL(V2S, I) (the paper's TRON loss)."""
    return (barlow_loss(rho_v1s, rho_v2s) + 0.5 * barlow_loss(rho_v1s, rho_i)
            + 0.5 * barlow_loss(rho_v2s, rho_i))


class Head(nn.Module):
    """[LayerNorm_R(ψ) ‖ standardised command features] -> 256 -> LeakyReLU -> 64 -> LeakyReLU -> 1."""

    def __init__(self, rep_dim: int):
        super().__init__()
        self.ln = nn.LayerNorm(rep_dim, eps=LN_EPS)
        self.fc1 = nn.Linear(rep_dim + CMD_FEATURES, 256)
        self.fc2 = nn.Linear(256, 64)
        self.fc3 = nn.Linear(64, 1)

    def forward(self, rep: torch.Tensor, cmd_std: torch.Tensor) -> torch.Tensor:
        x = torch.cat([self.ln(rep), cmd_std], dim=-1)
        h = F.leaky_relu(self.fc1(x), 0.01)
        return self.fc3(F.leaky_relu(self.fc2(h), 0.01))


class KinodynamicHeads(nn.Module):
    """The three independent heads (sliding, roll, bumpiness) on ψ and the command features."""

    def __init__(self, rep_dim: int):
        super().__init__()
        self.rep_dim = rep_dim
        self.register_buffer("cmd_mean", torch.zeros(CMD_FEATURES))
        self.register_buffer("cmd_std", torch.ones(CMD_FEATURES))
        self.register_buffer("label_mean", torch.zeros(3))
        self.register_buffer("label_std", torch.ones(3))
        self.sliding = Head(rep_dim)
        self.roll = Head(rep_dim)
        self.bumpiness = Head(rep_dim)

    def forward_z(self, rep: torch.Tensor, cmd: torch.Tensor) -> torch.Tensor:
        """Outputs in normalised label space, [B, 3] (the training target space).
        rep [B, R]; cmd [B, 8] raw commands (see command_features)."""
        c = (command_features(cmd) - self.cmd_mean) / self.cmd_std
        return torch.cat([self.sliding(rep, c), self.roll(rep, c), self.bumpiness(rep, c)], dim=-1)

    def normalise_labels(self, y: torch.Tensor) -> torch.Tensor:
        return (y - self.label_mean) / self.label_std

    def forward(self, rep: torch.Tensor, cmd: torch.Tensor) -> torch.Tensor:
        """Physical outputs [B, 3]: sliding (m/s), roll (rad/s²), bumpiness (m/s³)."""
        return self.forward_z(rep, cmd) * self.label_std + self.label_mean


class CahsorNets(nn.Module):
    """Every network of one model; its state_dict keys are the weight-file tensor names."""

    def __init__(self, rep: int = REP):
        super().__init__()
        self.vs = VisionSpeedEncoder(rep)
        self.inertia = InertiaEncoder(rep)
        self.projector = Projector(rep)
        self.heads_vs = KinodynamicHeads(rep)
        self.heads_i = KinodynamicHeads(rep)
        self.heads_vsi = KinodynamicHeads(2 * rep)

    encoders_frozen = False

    def freeze_encoders_(self) -> "CahsorNets":
        """For the downstream (heads) stage: encoders and projector get no gradients and stay in
        eval mode even when train() is called (in the original, .train() re-enabled their Dropout
        and BatchNorm statistics updates)."""
        self.encoders_frozen = True
        for mod in (self.vs, self.inertia, self.projector):
            mod.requires_grad_(False)
        return self.train(self.training)

    def train(self, mode: bool = True) -> "CahsorNets":
        super().train(mode)
        if self.encoders_frozen:
            for mod in (self.vs, self.inertia, self.projector):
                mod.eval()
        return self

    def heads(self, representation: str) -> KinodynamicHeads:
        return {"VS": self.heads_vs, "I": self.heads_i, "VSI": self.heads_vsi}[representation]

    def set_statistics(self, stats: dict[str, torch.Tensor]) -> None:
        """Install dataset statistics. Keys: speed_mean/std (2), accel_mean/std (3),
        gyro_mean/std (3), cmd_mean/std (10, the command features of command_features()),
        label_mean/std (3, order sliding, roll, bumpiness).
        Every std must be > 0 (add the training epsilon before calling)."""
        def put(buf: torch.Tensor, key: str) -> None:
            value = torch.as_tensor(stats[key], dtype=buf.dtype).reshape(buf.shape)
            if key.endswith("_std") and not bool((value > 0).all()):
                raise ValueError(f"statistic {key} must be > 0, got {value.tolist()}")
            if not bool(torch.isfinite(value).all()):
                raise ValueError(f"statistic {key} is not finite: {value.tolist()}")
            buf.copy_(value)

        with torch.no_grad():
            put(self.vs.speed.input_mean, "speed_mean")
            put(self.vs.speed.input_std, "speed_std")
            for s in ("accel", "gyro"):
                put(getattr(self.inertia, f"{s}_mean"), f"{s}_mean")
                put(getattr(self.inertia, f"{s}_std"), f"{s}_std")
            for h in (self.heads_vs, self.heads_i, self.heads_vsi):
                for key in ("cmd_mean", "cmd_std", "label_mean", "label_std"):
                    put(getattr(h, key), key)


def randomize_(model: CahsorNets, seed: int) -> CahsorNets:
    """Fixed random weights for tests: PyTorch's default init from the seed, then BatchNorm affine
    and running statistics, PReLU slope and normalisation statistics drawn at random so the BN fold
    and every normalisation are exercised."""
    g = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    for m in model.modules():
        if isinstance(m, (nn.Linear, nn.Conv2d, nn.LayerNorm)):
            m.reset_parameters()

    def u(shape, lo, hi):
        return lo + (hi - lo) * torch.rand(shape, generator=g, dtype=torch.float64)

    def nrm(shape, s):
        return s * torch.randn(shape, generator=g, dtype=torch.float64)

    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, nn.BatchNorm2d):
                c = m.num_features
                m.weight.copy_(u(c, 0.5, 1.5))
                m.bias.copy_(nrm(c, 0.1))
                m.running_mean.copy_(nrm(c, 0.2))
                m.running_var.copy_(u(c, 0.5, 2.0))
            elif isinstance(m, nn.LayerNorm):
                m.weight.copy_(u(m.normalized_shape, 0.5, 1.5))
                m.bias.copy_(nrm(m.normalized_shape, 0.1))
            elif isinstance(m, nn.PReLU):
                m.weight.copy_(u(1, 0.1, 0.4))
    stats = {
        "speed_mean": nrm(2, 0.5) + torch.tensor([1.5, 0.0], dtype=torch.float64),
        "speed_std": u(2, 0.5, 2.0),
        "accel_mean": nrm(3, 0.2) + torch.tensor([0.0, 0.0, 9.81], dtype=torch.float64),
        "accel_std": u(3, 0.5, 2.0),
        "gyro_mean": nrm(3, 0.02),
        "gyro_std": u(3, 0.2, 1.0),
        # v, δ of the candidate and the three history commands, then Δv, Δδ (small).
        "cmd_mean": nrm(CMD_FEATURES, 0.3) + torch.tensor([1.5, 0.0] * (1 + CMD_HISTORY) + [0.0, 0.0],
                                                          dtype=torch.float64),
        "cmd_std": torch.cat([u(CMD_RAW, 0.3, 2.0), u(2, 0.05, 0.3)]),
        "label_mean": nrm(3, 0.3),
        "label_std": u(3, 0.5, 2.0),
    }
    model.set_statistics(stats)
    return model


def parameter_count(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


__all__ = [
    "BN_EPS", "CMD_FEATURES", "CMD_HISTORY", "CMD_RAW", "CahsorNets", "ConvMishBN", "FS_HZ", "Head",
    "IMU_WINDOW", "InertiaEncoder", "KinodynamicHeads", "LABELS", "LN_EPS", "PSD_BINS", "Projector",
    "SkipBlock", "SpeedEncoder", "VisionEncoder", "VisionSpeedEncoder", "barlow_loss",
    "command_features", "parameter_count", "periodogram_psd", "randomize_", "tron_loss",
]
