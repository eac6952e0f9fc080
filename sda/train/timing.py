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


class PhaseClock:
    """Counts the policy's forward time (forward hooks) and reads the env's simulator
    seconds between ``start`` (just before the collector is asked for a batch) and
    ``batch`` (which returns that batch's phases), so resets between batches (a segment's
    start) count in none."""

    def __init__(self, policy: nn.Module, collector):
        self.collector = collector
        self.background = hasattr(collector, "background_phases")  # collects in a thread beside the learner
        env = None if self.background else getattr(collector, "env", None)  # only in-process collectors have one
        env = base_env(env) if env is not None else None
        self.env = env if hasattr(env, "sim_seconds") else None
        self.infer = 0.0
        self.sections: dict[str, float] = defaultdict(float)
        self._started = 0.0
        self._sim_at = self.env.sim_seconds if self.env is not None else 0.0
        self.hooks = [policy.register_forward_pre_hook(self._start), policy.register_forward_hook(self._stop)]

    def start(self):
        """A batch's collection begins now."""
        self.infer = 0.0
        self.sections.clear()
        if self.env is not None:
            self._sim_at = self.env.sim_seconds

    def _start(self, *args):
        self._started = time.perf_counter()

    def _stop(self, *args):
        self.infer += time.perf_counter() - self._started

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
            phases = self.collector.background_phases
            out |= {"time/collect_background_ms": 1000 * phases["collect"],
                    "time/simulate_ms": 1000 * phases["simulate"], "time/infer_ms": 1000 * phases["infer"],
                    "time/plumbing_ms": 1000 * (phases["collect"] - phases["simulate"] - phases["infer"])}
        if self.env is not None:
            simulate = self.env.sim_seconds - self._sim_at
            out |= {"time/simulate_ms": 1000 * simulate, "time/infer_ms": 1000 * self.infer,
                    "time/plumbing_ms": 1000 * (collect_seconds - simulate - self.infer)}
        return out

    def close(self):
        for hook in self.hooks:
            hook.remove()
