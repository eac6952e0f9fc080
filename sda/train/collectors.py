"""How a training run collects: one function per ``algo.collector``, each building a
TorchRL collector from an env factory (one env seed per worker), and the one place that
reads TorchRL's private state.

An exact mid-segment resume needs the tensordict TorchRL's in-process ``Collector``
carries from one batch to the next (the last observations and recurrent states): TorchRL
keeps it in the private ``_carrier`` attribute and has no public accessor.
``carried_state`` and ``restore_carried_state`` are the only code that touches it; they
check the attribute is there and name the TorchRL version they were written for.
"""

from __future__ import annotations

import functools
import socket

import torch
import torchrl
from tensordict import TensorDict
from torchrl.collectors import Collector, MultiAsyncCollector, MultiSyncCollector
from torchrl.collectors.distributed import DistributedCollector
from torchrl.weight_update import SharedMemWeightSyncScheme

from sda.config import COLLECTOR_NAMES, PPOConfig

CARRIER_TORCHRL = "0.15"  # the TorchRL release whose Collector keeps its carried tensordict in ``_carrier``


def sync_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device, collection: PPOConfig):
    return Collector(make_env(seed=seeds[0]), policy, frames_per_batch=frames_per_batch, total_frames=-1,
                     device=device)


def multi_sync_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device, collection: PPOConfig):
    # atomic: workers act with the weights of the last update_policy_weights_(), never a mix.
    # Threads: TorchRL would leave the learner max(1, threads - workers), 1 on 2 cores, but
    # workers and learner take turns (sync), so each side gets the cores while it works.
    threads = torch.get_num_threads()
    return MultiSyncCollector([functools.partial(make_env, seed=s) for s in seeds], policy,
                              frames_per_batch=frames_per_batch, total_frames=-1, device=device, cat_results=0,
                              weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)},
                              num_threads=threads, num_sub_threads=max(threads // len(seeds), 1))


class OverlappedCollector(MultiAsyncCollector):
    """TorchRL's ``MultiAsyncCollector``: the workers collect the next batch while the
    learner trains on this one, so on 2 cores collection and training overlap instead of
    taking turns. Each batch joins one yield per worker, [workers x envs, steps] like
    the other collectors, so PPO's batches are the same size.

    The price, as in APPO or Sample Factory: a batch is collected with the weights of
    one or two updates before (the worker takes new weights between two policy steps,
    wherever it is in its rollout), so PPO's ratio corrects for a slightly older
    behaviour policy, and when the weights land depends on timing. The workers' episodes
    also run on across segments (reseeding would discard the batch in flight), so resume
    is not bit-exact, and two runs of the same seed differ."""

    def iterator(self):
        pending = []
        for data in super().iterator():
            pending.append(data)
            if len(pending) == self.num_workers:
                yield torch.cat(pending, 0)
                pending = []

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        return seed if self.running else super().set_seed(seed, static_seed)

    def reset(self, reset_idx=None):
        if not self.running:  # only before the first batch: then no batch is in flight
            super().reset(reset_idx)


def overlapped_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device,
                         collection: PPOConfig):
    """Worker processes of one thread each; the learner keeps the rest of the cores
    (measured on 2 cores: a learner of 2 threads beside the worker trains 1.5x slower,
    its threads spinning against the worker's)."""
    threads = max(torch.get_num_threads() - len(seeds), 1)
    return OverlappedCollector([functools.partial(make_env, seed=s) for s in seeds], policy,
                               frames_per_batch=frames_per_batch // len(seeds), total_frames=-1, device=device,
                               weight_sync_schemes={"policy": SharedMemWeightSyncScheme(atomic=True)},
                               num_threads=threads, num_sub_threads=1)


def threaded_env(make_env, threads: int, seed: int):
    """Build an env in a collector worker, first giving the worker its share of the cores:
    torch's default (every core) in each of the workers and the learner thrashes the
    machine (measured: 2 workers on 2 cores ran 4x slower)."""
    torch.set_num_threads(threads)
    return make_env(seed=seed)


class FlatDistributedCollector(DistributedCollector):
    """TorchRL's ``DistributedCollector`` in sync mode, its batches reshaped from
    [workers, envs, steps] to [workers x envs, steps], the layout of the other collectors.

    TorchRL 0.15's worker cannot be reseeded (its "seeding" instruction fails to parse
    the seed) or reset remotely, so each worker keeps the env seed it was built with and
    its episodes run on across segments: resume is not bit-exact with this collector."""

    def iterator(self):
        for data in super().iterator():
            yield data.flatten(0, 1)

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        return seed

    def reset(self, reset_idx=None):
        pass


def distributed_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device, collection: PPOConfig):
    """Workers started by ``collection.launcher``: "mp" on this machine (they share its
    cores with the learner), "submitit" as SLURM jobs with ``collection.slurm``."""
    local = collection.launcher == "mp"
    threads = max(torch.get_num_threads() // len(seeds), 1) if local else torch.get_num_threads()
    return FlatDistributedCollector(
        [functools.partial(threaded_env, make_env, threads, s) for s in seeds], policy,
        frames_per_batch=frames_per_batch, total_frames=frames_per_batch * 10**12,  # endless: -1 never iterates
        device=device, sync=True, launcher=collection.launcher, slurm_kwargs=dict(collection.slurm) or None,
        tcp_port=free_port(), collector_class=Collector, backend="gloo")


def free_port() -> int:
    """A TCP port free on this machine now, for the learner's rendezvous with its workers."""
    with socket.socket() as sock:
        sock.bind(("", 0))
        return sock.getsockname()[1]


# algo.collector -> how to build it from an env factory, one env seed per worker.
COLLECTORS = {"sync": sync_collector, "multi_sync": multi_sync_collector, "overlapped": overlapped_collector,
              "distributed": distributed_collector}
assert set(COLLECTORS) == set(COLLECTOR_NAMES)


def build_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device, collection: PPOConfig):
    """The collector ``collection.collector`` names, one worker per seed."""
    return COLLECTORS[collection.collector](make_env, seeds, policy, frames_per_batch, device, collection)


def _carrier_of(collector: Collector):
    if not hasattr(collector, "_carrier"):
        raise RuntimeError(
            f"torchrl {torchrl.__version__}'s Collector keeps no '_carrier' (the tensordict carried between "
            f"batches, which torchrl {CARRIER_TORCHRL} keeps there): an exact mid-segment resume cannot read or "
            f"restore it. Pin torchrl {CARRIER_TORCHRL} (constraints.txt) or update sda/train/collectors.py")
    return collector._carrier


def carried_state(collector: Collector) -> tuple[dict, list[int]]:
    """The in-process collector's carried tensordict, as plain tensors and its batch size."""
    carrier = _carrier_of(collector)
    return carrier.to_dict(), list(carrier.batch_size)


def restore_carried_state(collector: Collector, tensors: dict, batch_size: list[int]):
    """Put back what ``carried_state`` read, so the next batch continues from it."""
    _carrier_of(collector)
    collector._carrier = TensorDict(tensors, batch_size=batch_size)
