"""Patch augmentation, batched in torch (the original code's albumentations pipeline, redone on
tensors so that it runs inside the training step):

- horizontal flip, p 0.5;
- shift ±10 %, scale 0.9–1.5 (the original allowed zooming in to 3×, which on a 64-pixel patch of
  a 1 m footprint leaves a few stones), rotation ±21°, p 0.75, zero border;
- a mild perspective (corners moved by up to 6 % of the side), p 0.5;
- brightness ±20 % and contrast ±20 %, always.

Inputs and outputs are float patches [B, 3, 64, 64] in [0, 1]; the generator makes it repeatable.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F


def _uniform(g: torch.Generator, n: int, lo: float, hi: float) -> torch.Tensor:
    return lo + (hi - lo) * torch.rand(n, generator=g)


def augment(x: torch.Tensor, g: torch.Generator, strength: float = 1.0) -> torch.Tensor:
    b = x.shape[0]
    if b == 0 or strength <= 0:
        return x
    flip = torch.rand(b, generator=g) < 0.5
    geo = torch.rand(b, generator=g) < 0.75
    ang = torch.where(geo, _uniform(g, b, -21, 21) * strength, torch.zeros(b)) * (math.pi / 180)
    scale = torch.where(geo, _uniform(g, b, 0.9, 1.0 + 0.5 * strength), torch.ones(b))
    shift = torch.where(geo[:, None], (torch.rand(b, 2, generator=g) * 2 - 1) * 0.2 * strength,
                        torch.zeros(b, 2))
    persp = (torch.rand(b, generator=g) < 0.5)[:, None] * (torch.rand(b, 2, generator=g) * 2 - 1) \
        * 0.12 * strength
    # Output pixel p (normalised -1..1) samples the input at A·p + t; zooming in = scale > 1
    # shrinks the sampled area.
    cos, sin = torch.cos(ang) / scale, torch.sin(ang) / scale
    sx = torch.where(flip, -torch.ones(b), torch.ones(b))
    theta = torch.stack([torch.stack([cos * sx, -sin, shift[:, 0]], 1),
                         torch.stack([sin * sx, cos, shift[:, 1]], 1)], 1)
    grid = F.affine_grid(theta, list(x.shape), align_corners=False)
    # Perspective as a projective term on the grid: w = 1 + px·u + py·v.
    u = grid[..., 0:1]
    v = grid[..., 1:2]
    w = 1.0 + persp[:, None, None, 0:1] * u + persp[:, None, None, 1:2] * v
    grid = grid / w
    y = F.grid_sample(x, grid, mode="bilinear", padding_mode="zeros", align_corners=False)
    bright = _uniform(g, b, 1 - 0.2 * strength, 1 + 0.2 * strength)[:, None, None, None]
    contrast = _uniform(g, b, 1 - 0.2 * strength, 1 + 0.2 * strength)[:, None, None, None]
    mean = y.mean(dim=(1, 2, 3), keepdim=True)
    y = ((y - mean) * contrast + mean) * bright
    return y.clamp(0.0, 1.0)
