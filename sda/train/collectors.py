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

import copy
import functools
import socket
import time
from concurrent.futures import Future, ThreadPoolExecutor

import torch
import torchrl
from tensordict import TensorDict
from torchrl.collectors import Collector, MultiAsyncCollector, MultiSyncCollector
from torchrl.collectors.distributed import DistributedCollector
from torchrl.weight_update import SharedMemWeightSyncScheme

from sda.config import COLLECTOR_NAMES, PPOConfig
from sda.envs.torchrl_env import base_env
from sda.models.collection import drawing_from
from sda.train.timing import CollectionClock

CARRIER_TORCHRL = "0.15"  # the TorchRL release whose Collector keeps its carried tensordict in ``_carrier``


def sync_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device, collection: PPOConfig):
    return Collector(make_env(seed=seeds[0]), policy, frames_per_batch=frames_per_batch, total_frames=-1,
                     device=device)


class PipelinedCollector(Collector):
    """TorchRL's in-process ``Collector``, collecting the next batch in a thread while the
    learner trains on this one (``collect_ahead``), so on 2 cores the simulator and the
    update run side by side instead of taking turns (the GIL is released in MuJoCo and in
    torch's kernels).

    It acts with its own copy of the policy ("behaviour"), loaded with the learner's
    weights when a batch starts: batch k+1 is collected with the weights from before the
    update on batch k, one update old, always (PPO's ratio corrects for it, as for any
    behaviour policy). Its actions draw from its own generator (``GeneratorSampler``), not
    from the global one the learner draws minibatches and its entropy estimate from, so
    which numbers each side gets does not depend on timing, and no batch is collected
    ahead across a segment's end. It is not replayed bit for bit: the learner's arithmetic
    can differ in its last bits from run to run while the thread works beside it
    (docs/scaling.md), which is why ``sync`` is the default. A run stopped mid-segment
    continues that segment from a fresh seed, as with worker processes (the batch in
    flight is not kept).

    The learner and the collection thread share the cores: while it lives, torch gets half
    of them on each side (on 2 cores one thread each: docs/benchmarks.md). With one thread
    (``threads=1``, a one-core lane) there is no core to overlap on: the next batch is then
    collected in place, before the update, which gives the same run without a second busy
    thread."""

    def __init__(self, env, policy, **kwargs):
        self._threads = torch.get_num_threads()
        torch.set_num_threads(max(self._threads // 2, 1))
        self._in_thread = self._threads >= 2
        self.generator = torch.Generator(device=kwargs.get("device") or "cpu")
        super().__init__(env, drawing_from(copy.deepcopy(policy), self.generator), **kwargs)
        behaviour = [*self.policy.parameters(), *self.policy.buffers()]
        learner = [*policy.parameters(), *policy.buffers()]
        if [t.shape for t in behaviour] != [t.shape for t in learner]:
            raise RuntimeError("the pipelined collector's copy of the policy does not match the learner's")
        self._weights = list(zip(behaviour, learner, strict=True))
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="collect-ahead")
        self._pending: Future | None = None
        self._source = None
        self._clock = CollectionClock(self.policy, base_env(self.env))
        self.background_phases: dict[str, float] = {}  # the logged phases of the batch last delivered

    def _load_learner_weights(self):
        with torch.no_grad():
            for mine, theirs in self._weights:
                mine.copy_(theirs)

    def _collect(self) -> tuple[TensorDict, dict[str, float]]:
        """One batch, and where its collection's time went in the thread that collected it
        (``time/collect_background_ms`` and its simulate, infer and plumbing)."""
        self._clock.start()
        started = time.perf_counter()
        if self._source is None:
            self._source = super().iterator()
        batch = next(self._source)
        seconds = time.perf_counter() - started
        return batch, {"time/collect_background_ms": 1000 * seconds, **self._clock.phases(seconds)}

    def _deliver(self, collected: tuple[TensorDict, dict[str, float]]) -> TensorDict:
        batch, self.background_phases = collected
        return batch

    def collect_ahead(self):
        """Start collecting the next batch now, with the learner's weights of this moment."""
        self._require_idle("collect_ahead")
        self._load_learner_weights()
        if self._in_thread:
            self._pending = self._pool.submit(self._collect)
        else:
            self._pending = Future()
            self._pending.set_result(self._collect())

    def iterator(self):
        while True:
            if self._pending is None:
                self._load_learner_weights()
                yield self._deliver(self._collect())
            else:
                pending, self._pending = self._pending, None
                yield self._deliver(pending.result())

    def update_policy_weights_(self, *args, **kwargs):
        """Nothing to do: the behaviour copy takes the learner's weights when a batch starts."""

    def _require_idle(self, action: str):
        if self._pending is not None:
            raise RuntimeError(f"pipelined collector: {action} while a batch is being collected ahead "
                               "(collect_ahead is for a batch whose successor is in the same segment)")

    def set_seed(self, seed: int, static_seed: bool = False) -> int:
        self._require_idle("set_seed")
        self.generator.manual_seed(seed)
        return super().set_seed(seed, static_seed)

    def reset(self, index=None, **kwargs):
        self._require_idle("reset")
        super().reset(index, **kwargs)

    def shutdown(self, *args, **kwargs):
        if self._pending is not None:  # a stop mid-segment: let the batch in flight finish, then drop it
            self._pending.exception()
            self._pending = None
        self._pool.shutdown(wait=True)
        self._clock.close()
        torch.set_num_threads(self._threads)
        return super().shutdown(*args, **kwargs)


def collect_ahead(collector):
    """After the trainer got a batch whose successor is in the same segment: let a
    pipelined collector start on that successor while the batch trains (others: nothing)."""
    if isinstance(collector, PipelinedCollector):
        collector.collect_ahead()


def pipelined_collector(make_env, seeds: list[int], policy, frames_per_batch: int, device,
                        collection: PPOConfig):
    return PipelinedCollector(make_env(seed=seeds[0]), policy, frames_per_batch=frames_per_batch, total_frames=-1,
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
COLLECTORS = {"sync": sync_collector, "pipelined": pipelined_collector, "multi_sync": multi_sync_collector,
              "overlapped": overlapped_collector, "distributed": distributed_collector}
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
