"""Stopping a run cleanly and going on exactly where it stopped.

SIGTERM, SIGINT and SIGUSR1 (what SLURM sends before it ends or requeues a job) stop a
run at the next batch boundary (``StopSignals``): it writes a checkpoint there and exits
with ``EXIT_INTERRUPTED`` (75). With the sync collector in one process that checkpoint
also keeps the env's state, the collector's carried tensordict and torch's RNG (a
``.run`` sidecar: ``capture_run_state``), so a resumed run goes on mid-segment exactly as
if it had never stopped (``restore_run_state``).
"""

from __future__ import annotations

import logging
import signal
from pathlib import Path

import torch

from sda.train.collectors import carried_state, restore_carried_state

log = logging.getLogger(__name__)

EXIT_INTERRUPTED = 75  # sysexits' EX_TEMPFAIL: "try again"; a requeued job resumes
STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGUSR1)
RUN_STATE = ".run"  # the sidecar of an interrupted run's env state


def load_run_state(path: Path) -> dict:
    """An interrupted run's ``.run`` sidecar: tensors and plain data, read with
    ``weights_only=True`` (a file holding anything else, such as a pickled object whose
    unpickling would run code, is refused, naming the file)."""
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - anything but tensors and plain data
        raise ValueError(f"{path} is not an SDA run-state file (torch.load with weights_only=True failed: "
                         f"{type(err).__name__}): it is not read. Resume from an earlier checkpoint of the run "
                         "(move this checkpoint and its sidecars away)") from None
    if not isinstance(state, dict) or not {"env", "carrier", "carrier_shape", "torch_rng"} <= set(state):
        raise ValueError(f"{path} is not an SDA run-state file (it lacks the env, carrier and rng state): it is "
                         "not read. Resume from an earlier checkpoint of the run (move this checkpoint and its "
                         "sidecars away)")
    return state


class TrainingInterrupted(Exception):
    """A stop signal ended the run after it wrote a checkpoint; resume continues it."""

    def __init__(self, signal_name: str, checkpoint: Path | None):
        super().__init__(f"{signal_name}: stopped at a batch boundary after writing {checkpoint}; "
                         "continue with resume=true (or resume=auto)")
        self.checkpoint = checkpoint


class StopSignals:
    """Catch the stop signals while a run trains: the first one asks the loop to stop at
    the next batch boundary (``requested`` names it), a second one stops at once."""

    def __init__(self):
        self.requested: str | None = None
        self._previous: dict = {}

    def _handle(self, signum, frame):
        name = signal.Signals(signum).name
        if self.requested is not None:
            raise KeyboardInterrupt(f"{name} again: stopping at once, without a checkpoint")
        self.requested = name
        log.warning("%s: writing a checkpoint at the next batch boundary, then stopping (send it again to stop "
                    "at once)", name)

    def __enter__(self):
        try:
            self._previous = {sig: signal.signal(sig, self._handle) for sig in STOP_SIGNALS}
        except ValueError:  # not the main thread (a launcher's worker thread): the default handlers stay
            log.warning("stop signals cannot be caught outside the main thread; a signal stops this run at once")
        return self

    def __exit__(self, *exc):
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)


def capture_run_state(collector) -> dict:
    """What an in-process sync collector needs to continue mid-segment: the env's state,
    the tensordict it carries to the next batch and torch's RNG."""
    carrier, shape = carried_state(collector)
    return {"env": collector.env.run_state(), "carrier": carrier, "carrier_shape": shape,
            "torch_rng": torch.get_rng_state()}


def restore_run_state(collector, state: dict):
    """Put back what ``capture_run_state`` kept (read with ``load_run_state``)."""
    collector.env.load_run_state(state["env"])
    restore_carried_state(collector, state["carrier"], state["carrier_shape"])
    torch.set_rng_state(state["torch_rng"])
