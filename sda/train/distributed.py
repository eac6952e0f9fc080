"""DD-PPO with ``torch.distributed`` (Wijmans et al., 2020): ``torchrun --nproc_per_node=K
train.py ...``. Every rank collects with its own envs (seeded apart) and computes its own
gradients; the gradients are averaged across ranks (all-reduce) before each optimiser
step, so all ranks hold the same weights. Rank 0 alone logs and writes checkpoints;
every rank resumes from them. gloo on the CPU, nccl on CUDA.
"""

from __future__ import annotations

import datetime
import hashlib
import os
from dataclasses import dataclass

import torch
import torch.distributed as dist

# seconds to wait for every rank to join; a rendezvous nobody answers stops after this
RENDEZVOUS_TIMEOUT_S = int(os.environ.get("SDA_RENDEZVOUS_TIMEOUT_S", "60"))


@dataclass(frozen=True)
class Ranks:
    rank: int = 0
    world: int = 1

    @property
    def main(self) -> bool:
        return self.rank == 0


def init_ranks(device: str) -> Ranks:
    """The process group under torchrun (WORLD_SIZE > 1); a single rank otherwise."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    if world == 1:
        return Ranks()
    backend = "nccl" if str(device).startswith("cuda") else "gloo"
    try:
        dist.init_process_group(backend, timeout=datetime.timedelta(seconds=RENDEZVOUS_TIMEOUT_S))
    except Exception as err:  # noqa: BLE001 - torch raises many kinds here; the user needs one message
        raise RuntimeError(f"could not join the torchrun process group ({backend}, MASTER_ADDR="
                           f"{os.environ.get('MASTER_ADDR')}, MASTER_PORT={os.environ.get('MASTER_PORT')}) within "
                           f"{RENDEZVOUS_TIMEOUT_S} s: {type(err).__name__}: {err}") from None
    return Ranks(dist.get_rank(), dist.get_world_size())


def same_on_all_ranks(value, what: str, ranks: Ranks):
    """Rank 0's ``value``; a clear error on any rank whose own differs (a torchrun launch
    with other overrides on some rank, or a run directory that differs)."""
    if ranks.world == 1:
        return value
    gathered = [None] * ranks.world
    dist.all_gather_object(gathered, value)
    for r, other in enumerate(gathered):
        if other != gathered[0]:
            raise ValueError(f"torchrun rank {r} has another {what} than rank 0: every rank needs the same "
                             f"command line (and an explicit hydra.run.dir); rank 0: {gathered[0]!r}, "
                             f"rank {r}: {other!r}")
    return gathered[0]


def average_gradients(parameters, ranks: Ranks):
    """Average every gradient over the ranks, in place."""
    if ranks.world == 1:
        return
    for p in parameters:
        if p.grad is not None:
            dist.all_reduce(p.grad, op=dist.ReduceOp.SUM)
            p.grad /= ranks.world


def any_rank(flag: bool, ranks: Ranks) -> bool:
    """Whether ``flag`` holds on any rank, so that all ranks stop at the same batch (a stop
    signal reaches each rank at its own moment)."""
    if ranks.world == 1:
        return flag
    value = torch.tensor([float(flag)])
    dist.all_reduce(value, op=dist.ReduceOp.MAX)
    return bool(value.item())


def weights_digest(module: torch.nn.Module) -> str:
    h = hashlib.sha256()
    for value in module.state_dict().values():
        h.update(value.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()


def check_in_sync(module: torch.nn.Module, ranks: Ranks):
    """Raise if the ranks' weights differ (they must stay bit-identical)."""
    same_on_all_ranks(weights_digest(module), "set of weights (the ranks diverged)", ranks)


def close(ranks: Ranks):
    if ranks.world > 1 and dist.is_initialized():
        dist.destroy_process_group()
