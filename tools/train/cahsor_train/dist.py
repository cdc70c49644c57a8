"""Data-parallel training under torchrun (DDP): gloo on CPU, NCCL on CUDA; one process and no
torchrun is the same code with a world of one.

What makes N processes train the model one process trains:
- the global batch is fixed; each rank takes batch / N samples of its own shard of the data;
- the self-supervised losses (Barlow Twins, VICReg) need statistics over the whole batch, so the
  embeddings are gathered from every rank with a gather that passes gradients back
  (GatherWithGrad): every rank computes the loss of the global batch, and DDP's averaging of
  the parameter gradients then gives exactly the one-process gradient;
- every rank runs the same number of steps per epoch (the smallest shard decides);
- validation sums are all-reduced, so every rank selects the same epoch.
BatchNorm statistics are those of each rank's part of the batch (SyncBatchNorm on CUDA only).
"""

from __future__ import annotations

import os

import torch
import torch.distributed as dist


def torchrun(python: str, nproc: int, module: str, args: list[str], log_dir: str) -> list[str]:
    """The torchrun command line for `python -m module args` on nproc local processes.

    The std-stream options are spelled as per-rank maps (stdout teed to the console and to
    log_dir) because torch 1.13 on Python 3.11 cannot parse the single-number form, default
    included: its Std.from_str looks the value up by iterating a Flag enum, which no longer
    yields the zero member (NONE) or the combined one (ALL), and torchrun dies with
    "'NoneType' object has no attribute 'get'"."""
    streams = ",".join(f"{r}:1" for r in range(nproc))
    return [python, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={nproc}",
            "--redirects", streams, "--tee", streams, "--log_dir", log_dir, "-m", module, *args]


class Dist:
    def __init__(self):
        self.world = int(os.environ.get("WORLD_SIZE", "1"))
        self.rank = int(os.environ.get("RANK", "0"))
        self.local_rank = int(os.environ.get("LOCAL_RANK", "0"))
        self.device = torch.device("cpu")
        self.backend = None
        if self.world > 1 and not dist.is_initialized():
            if torch.cuda.is_available():
                self.backend = "nccl"
                self.device = torch.device("cuda", self.local_rank)
                torch.cuda.set_device(self.device)
            else:
                self.backend = "gloo"
                # Every rank on this machine (torchrun --standalone): gloo talks over loopback,
                # whatever the host name resolves to.
                if os.environ.get("LOCAL_WORLD_SIZE") == str(self.world):
                    os.environ.setdefault("GLOO_SOCKET_IFNAME", "lo")
            dist.init_process_group(self.backend)
        elif torch.cuda.is_available() and os.environ.get("CAHSOR_TRAIN_CUDA") == "1":
            self.device = torch.device("cuda", self.local_rank)

    @property
    def enabled(self) -> bool:
        return self.world > 1

    @property
    def main(self) -> bool:
        return self.rank == 0

    def all_sum(self, t: torch.Tensor) -> torch.Tensor:
        if self.enabled:
            t = t.to(self.device)
            dist.all_reduce(t, op=dist.ReduceOp.SUM)
        return t.cpu()

    def all_min(self, v: int) -> int:
        if not self.enabled:
            return v
        t = torch.tensor([v], dtype=torch.int64, device=self.device)
        dist.all_reduce(t, op=dist.ReduceOp.MIN)
        return int(t.item())

    def gather(self, x: torch.Tensor) -> torch.Tensor:
        """All ranks' x concatenated along dim 0 (rank order), differentiable."""
        if not self.enabled:
            return x
        return GatherWithGrad.apply(x)

    def gather_rows(self, x):
        """numpy rows of every rank concatenated in rank order (any row counts)."""
        if not self.enabled:
            return x
        import numpy as np
        parts = [None] * self.world
        dist.all_gather_object(parts, x)
        return np.concatenate(parts)

    def barrier(self) -> None:
        if self.enabled:
            dist.barrier()

    def shard(self, n: int) -> list[int]:
        """This rank's items of range(n) (round robin: rank, rank + world, ...)."""
        return list(range(self.rank, n, self.world))

    def close(self) -> None:
        if self.enabled and dist.is_initialized():
            dist.destroy_process_group()


class GatherWithGrad(torch.autograd.Function):
    """all_gather whose backward sums the gradient of the gathered tensor over the ranks and hands
    each rank its own slice (an all_reduce: gloo has no reduce_scatter). Every rank must pass a
    tensor of the same shape."""

    @staticmethod
    def forward(ctx, x):
        world = dist.get_world_size()
        parts = [torch.empty_like(x) for _ in range(world)]
        dist.all_gather(parts, x.contiguous())
        ctx.n = x.shape[0]
        ctx.rank = dist.get_rank()
        return torch.cat(parts, 0)

    @staticmethod
    def backward(ctx, g):
        g = g.contiguous().clone()
        dist.all_reduce(g, op=dist.ReduceOp.SUM)
        return g[ctx.rank * ctx.n:(ctx.rank + 1) * ctx.n]
