"""An independent reading of models/FORMAT.md §2-3: the forward passes written only from the
file's tensors (names, layouts, folded BN), as the C++ side must implement them. Test oracle only;
the networks themselves are defined once, in cahsor_nets.nets."""

import numpy as np
import torch
import torch.nn.functional as F


class FileNets:
    def __init__(self, tensors: dict[str, np.ndarray]):
        self.t = {k: torch.from_numpy(np.asarray(v, dtype=np.float64)) for k, v in tensors.items()}

    def lin(self, p, x):
        return x @ self.t[f"{p}.weight"].T + self.t[f"{p}.bias"]

    @staticmethod
    def mish(x):
        sp = torch.where(x > 20, x, torch.log1p(torch.exp(torch.clamp(x, max=20))))
        return x * torch.tanh(sp)

    def cbm(self, conv, bn, x, stride=1, pad=1):
        y = self.mish(F.conv2d(x, self.t[f"{conv}.weight"], stride=stride, padding=pad))
        return y * self.t[f"{bn}.scale"][:, None, None] + self.t[f"{bn}.shift"][:, None, None]

    def skip(self, p, x):
        h = self.cbm(f"{p}.conv1", f"{p}.bn1", x)
        return x + self.cbm(f"{p}.conv2", f"{p}.bn2", h)

    def vision(self, x):
        v = "vs.vision"
        x = F.max_pool2d(self.cbm(f"{v}.block1.conv", f"{v}.block1.bn", x), 2, 2)
        x = self.skip(f"{v}.skip1", x)
        x = F.max_pool2d(self.cbm(f"{v}.block2.conv", f"{v}.block2.bn", x), 2, 2)
        x = self.skip(f"{v}.skip2", x)
        x = F.avg_pool2d(self.cbm(f"{v}.block3.conv", f"{v}.block3.bn", x), 2, 2)
        x = self.skip(f"{v}.skip3", x)
        x = self.cbm(f"{v}.block4.conv", f"{v}.block4.bn", x, stride=3, pad=1)
        x = self.skip(f"{v}.skip4", x)
        return self.lin(f"{v}.fc", x.reshape(x.shape[0], 256))

    def speed(self, s):
        n = (s - self.t["vs.speed.input_mean"]) / self.t["vs.speed.input_std"]
        return self.lin("vs.speed.fc2", self.mish(self.lin("vs.speed.fc1", n)))

    @staticmethod
    def l2(x):
        return x / torch.clamp(torch.sqrt((x * x).sum(-1, keepdim=True)), min=1e-12)

    def vs(self, patch, speed):
        h = torch.cat([self.vision(patch), self.speed(speed)], -1)
        return self.l2(self.lin("vs.fc2", self.mish(self.lin("vs.fc1", h))))

    @staticmethod
    def psd(x):
        # Direct DFT, written from the formula in FORMAT.md §3.4, no FFT.
        n = x.shape[-2]
        d = x - x.mean(-2, keepdim=True)
        k = torch.arange(n // 2 + 1, dtype=torch.float64)[:, None]
        ang = 2 * np.pi * k * torch.arange(n, dtype=torch.float64)[None, :] / n
        re, im = torch.cos(ang) @ d, -torch.sin(ang) @ d
        p = (re * re + im * im) / (200.0 * n)
        p[..., 1:n // 2, :] *= 2
        return p

    def psd_features(self, x, s):
        n = (x - self.t[f"inertia.{s}_mean"]) / self.t[f"inertia.{s}_std"]
        p = self.psd(n)  # [B, 201, 3]
        return p.reshape(p.shape[0], 603)  # bin-major: index 3k + axis

    def inertia(self, accel, gyro):
        br = []
        for s, x in (("accel", accel), ("gyro", gyro)):
            br.append(self.lin(f"inertia.{s}.fc2", self.mish(self.lin(f"inertia.{s}.fc1", self.psd_features(x, s)))))
        return self.l2(self.lin("inertia.fc2", self.mish(self.lin("inertia.fc1", torch.cat(br, -1)))))

    def projector(self, x):
        h = self.lin("projector.fc1", x)
        a = self.t["projector.prelu.weight"][0]
        return self.lin("projector.fc2", torch.where(h >= 0, h, a * h))

    def heads_z(self, p, rep, cmd):
        # Command features: raw (v, δ, v₋₁, δ₋₁, v₋₂, δ₋₂, v₋₃, δ₋₃), then v − v₋₁, δ − δ₋₁.
        f = torch.cat([cmd, cmd[:, 0:2] - cmd[:, 2:4]], -1)
        c = (f - self.t[f"{p}.cmd_mean"]) / self.t[f"{p}.cmd_std"]
        mu = rep.mean(-1, keepdim=True)
        var = ((rep - mu) ** 2).mean(-1, keepdim=True)
        outs = []
        for h in ("sliding", "roll", "bumpiness"):
            y = (rep - mu) / torch.sqrt(var + 1e-5) * self.t[f"{p}.{h}.ln.weight"] + self.t[f"{p}.{h}.ln.bias"]
            y = F.leaky_relu(self.lin(f"{p}.{h}.fc1", torch.cat([y, c], -1)), 0.01)
            y = F.leaky_relu(self.lin(f"{p}.{h}.fc2", y), 0.01)
            outs.append(self.lin(f"{p}.{h}.fc3", y))
        return torch.cat(outs, -1)

    def heads(self, p, rep, cmd):
        return self.heads_z(p, rep, cmd) * self.t[f"{p}.label_std"] + self.t[f"{p}.label_mean"]

    def novelty(self, kind, psi):
        """FORMAT.md §3.8, written with an explicit loop over the components."""
        p = f"novelty_{kind}"
        d = psi - self.t[f"{p}.mean"]
        comp, var = self.t[f"{p}.components"], self.t[f"{p}.variances"]
        q = torch.zeros(psi.shape[0], dtype=torch.float64)
        r = d.clone()
        for j in range(comp.shape[0]):
            pj = (d * comp[j]).sum(-1)
            q = q + pj * pj / var[j]
            r = r - pj[:, None] * comp[j]
        return torch.sqrt(q + (r * r / self.t[f"{p}.residual_variances"]).sum(-1))
