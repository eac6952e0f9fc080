"""Where a training batch's time goes, measured by the trainer itself and logged with
every batch (``time/*_ms``, in the CSV logs, TensorBoard and wandb alike).

collect (the collector's whole batch) = simulate (inside ``SocialNavSim.step`` and
``reset``) + infer (the collection policy's forwards) + plumbing (the rest: transforms,
TensorDict copies, the collector's own bookkeeping); update is everything after the batch
arrived (advantages, the PPO or adapter updates, logging). Simulate and infer are counted
where the collector runs in this process (``algo.collector=sync``); with worker processes
only collect and update are logged. With ``algo.collector=pipelined`` collect is what the
learner waited for its batch, and ``time/collect_background_ms`` (with its simulate, infer
and plumbing) what collecting it took in the collection thread, beside the update before.
Within the update, a trainer times its own sections (``PhaseClock.section``: stage 1's
advantages, loss, backward and optimiser; stage 2's true latent, replay buffer and
adapter), logged as ``time/update_<section>_ms``.
"""

from __future__ import annotations

import contextlib
import time
from collections import defaultdict

from torch import nn

from sda.envs.torchrl_env import base_env


class CollectionClock:
    """Where a collection goes: the policy's forward time (forward hooks) and the env's
    simulator seconds between ``start`` and ``phases``, the rest plumbing. One per thread
    that collects (the trainer's, for ``sync``; the pipelined collector's own)."""

    def __init__(self, policy: nn.Module, env):
        self.env = env  # the base env, which counts its simulator seconds
        self.infer = 0.0
        self._started = 0.0
        self._sim_at = env.sim_seconds
        self.hooks = [policy.register_forward_pre_hook(self._start), policy.register_forward_hook(self._stop)]

    def start(self):
        """A collection begins now."""
        self.infer = 0.0
        self._sim_at = self.env.sim_seconds

    def _start(self, *args):
        self._started = time.perf_counter()

    def _stop(self, *args):
        self.infer += time.perf_counter() - self._started

    def phases(self, collect_seconds: float) -> dict:
        """The collection since ``start``, which took ``collect_seconds``, as logged scalars."""
        simulate = self.env.sim_seconds - self._sim_at
        return {"time/simulate_ms": 1000 * simulate, "time/infer_ms": 1000 * self.infer,
                "time/plumbing_ms": 1000 * (collect_seconds - simulate - self.infer)}

    def close(self):
        for hook in self.hooks:
            hook.remove()


class PhaseClock:
    """A batch's phases between ``start`` (just before the collector is asked for a batch)
    and ``batch`` (which returns them), so resets between batches (a segment's start)
    count in none: the collection's split where it runs in this thread (a
    ``CollectionClock``), or the one a pipelined collector measured in its own, and the
    update's sections."""

    def __init__(self, policy: nn.Module, collector):
        self.collector = collector
        self.background = hasattr(collector, "background_phases")  # collects in a thread beside the learner
        env = None if self.background else getattr(collector, "env", None)  # only in-process collectors have one
        env = base_env(env) if env is not None else None
        self.collection = CollectionClock(policy, env) if hasattr(env, "sim_seconds") else None
        self.sections: dict[str, float] = defaultdict(float)

    def start(self):
        """A batch's collection begins now."""
        self.sections.clear()
        if self.collection is not None:
            self.collection.start()

    @contextlib.contextmanager
    def section(self, name: str):
        """Add the time inside the ``with`` block to the update's section ``name``."""
        started = time.perf_counter()
        try:
            yield
        finally:
            self.sections[name] += time.perf_counter() - started

    def batch(self, collect_seconds: float, update_seconds: float) -> dict:
        out = {"time/collect_ms": 1000 * collect_seconds, "time/update_ms": 1000 * update_seconds}
        out |= {f"time/update_{name}_ms": 1000 * seconds for name, seconds in self.sections.items()}
        if self.background:
            out |= self.collector.background_phases
        if self.collection is not None:
            out |= self.collection.phases(collect_seconds)
        return out

    def close(self):
        if self.collection is not None:
            self.collection.close()
