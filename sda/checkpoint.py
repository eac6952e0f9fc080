"""Run directories and their checkpoints: nothing saved is lost.

* A checkpoint is a plain dict of state dicts, tensors and the run's config as builtin
  types, loaded with ``weights_only=True``. It is written to a temporary file and renamed,
  so a kill mid-write never leaves a broken "latest" checkpoint behind; a failed write
  (a full disk) deletes its partial file and stops naming the path, the free space and
  the last good checkpoint; stale temporary files are swept at start. Resuming skips an
  unreadable newest checkpoint for the previous kept one, and says so.
* Beside a checkpoint ``ckpt_F.pt`` a run may keep sidecars ``ckpt_F<suffix>`` (stage 2's
  replay buffer ``.replay``, an interrupted run's env state ``.run``): written before the
  checkpoint that names them, with their sha256 in it, and rotated with it. They are read
  only to resume the run directory they belong to, and only when their digest matches.
* ``claim_run_dir`` holds a lock on a run directory for as long as a run writes there
  (a second process refuses at once) and refuses a fresh start into a directory that
  already holds a run's outputs.
"""

from __future__ import annotations

import contextlib
import copy
import fcntl
import hashlib
import logging
import os
import shutil
import sys
from pathlib import Path

import torch

log = logging.getLogger(__name__)

PREFIX = "ckpt_"
REQUIRED_KEYS = ("model", "config", "frames")
# Settings added after checkpoints were first written, with the value those older
# checkpoints were trained with (their stored config lacks the key). ``load_checkpoint``
# fills them in, so every reader (resume, init_from, stage 2's stage-1 checkpoint,
# evaluation) sees an old checkpoint alike.
LEGACY_DEFAULTS = {"transforms": {"traj_window": "current"}, "stage2": {"history_inputs": ["perception"]},
                   "model": {"cnn_precision": "float32", "perception": "small", "core_layers": 1,
                             "detector": "boxes", "action_dist": "tanh_normal"}}
LOCK_FILE = ".sda.lock"


class Checkpoints:
    """The ``keep`` newest ``ckpt_<frames>.pt`` of a folder, each with its sidecars; a
    sidecar suffix in ``newest_only`` (a large one, such as stage 2's replay buffer) is
    kept beside the newest checkpoint only."""

    def __init__(self, folder: Path, keep: int = 2, newest_only: tuple[str, ...] = ()):
        self.folder = Path(folder)
        self.keep = keep
        self.newest_only = newest_only

    def sweep_partial(self):
        """Delete temporary files a killed or failed write left behind, and sidecars whose
        checkpoint is gone."""
        if not self.folder.is_dir():
            return
        for tmp in filter(written_here, self.folder.glob(f"{PREFIX}*.tmp")):
            log.warning("removing %s, a partial checkpoint or sidecar from an earlier write", tmp)
            remove_path(tmp)
        for sidecar in filter(written_here, self.folder.glob(f"{PREFIX}*.*")):
            if sidecar.suffix != ".pt" and not sidecar.with_suffix(".pt").exists():
                log.warning("removing %s, a sidecar without its checkpoint", sidecar)
                remove_path(sidecar)

    def save(self, state: dict, frames: int, sidecars: dict | None = None) -> Path:
        """Write ``state`` as ``ckpt_<frames>.pt``; ``sidecars`` maps a suffix to a function
        that writes that sidecar (a file or a folder) at the path it is given."""
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / f"{PREFIX}{frames:012d}.pt"
        tmp = path.with_suffix(".tmp")
        try:
            state = {**state, "sidecars": {suffix: write_sidecar(sidecar_path(path, suffix), write)
                                           for suffix, write in (sidecars or {}).items()}}
            torch.save(state, tmp)
            os.replace(tmp, path)
        except (OSError, RuntimeError) as err:
            tmp.unlink(missing_ok=True)
            raise OSError(f"could not write checkpoint {path} ({err}); "
                          f"{free_mib(self.folder):.1f} MiB free on its disk; "
                          f"the last good checkpoint is {self.latest() or 'none'}") from err
        for old in self.all()[:-self.keep]:
            remove_with_sidecars(old)
        for older in self.all()[:-1]:
            for suffix in self.newest_only:
                remove_path(sidecar_path(older, suffix))
        return path

    def all(self) -> list[Path]:
        """The checkpoints, oldest first: files named ``ckpt_<frames>.pt`` only, so a
        user's ``ckpt_backup.pt`` beside them is neither read nor deleted."""
        found = self.folder.glob(f"{PREFIX}*.pt") if self.folder.is_dir() else []
        return sorted(p for p in found if written_here(p) and p.suffixes == [".pt"])

    def latest(self) -> Path | None:
        found = self.all()
        return found[-1] if found else None

    def load_latest(self) -> tuple[Path, dict] | None:
        """The newest readable checkpoint and its state; an unreadable one is skipped for
        the previous kept one, with a warning naming both."""
        found = self.all()
        for i, path in enumerate(reversed(found)):
            try:
                return path, load_checkpoint(path)
            except ValueError as err:
                if i + 1 < len(found):
                    log.warning("%s; resuming from the previous checkpoint %s instead", err, found[-2 - i])
                else:
                    raise
        return None


def written_here(path: Path) -> bool:
    """Whether a file of a checkpoints folder is one this module writes (``ckpt_<frames>``
    then suffixes): only those are read, replaced or removed."""
    return path.name[len(PREFIX):].split(".", 1)[0].isdigit()


def sidecar_path(checkpoint: Path, suffix: str) -> Path:
    return Path(checkpoint).with_suffix(suffix)


def remove_path(path: Path):
    if path.is_dir():
        shutil.rmtree(path)
    else:
        path.unlink(missing_ok=True)


def remove_with_sidecars(checkpoint: Path):
    for sidecar in checkpoint.parent.glob(f"{checkpoint.stem}.*"):
        if sidecar != checkpoint:
            remove_path(sidecar)
    checkpoint.unlink(missing_ok=True)


def tree_digest(path: Path) -> str:
    """sha256 over a file, or over a folder's relative file names and contents."""
    digest = hashlib.sha256()
    files = sorted(p for p in path.rglob("*") if p.is_file()) if path.is_dir() else [path]
    for file in files:
        if path.is_dir():
            digest.update(str(file.relative_to(path)).encode())
        with open(file, "rb") as handle:
            for block in iter(lambda: handle.read(1 << 20), b""):
                digest.update(block)
    return digest.hexdigest()


def write_sidecar(path: Path, write) -> str:
    """Write a sidecar through a temporary name and return its digest."""
    tmp = path.with_name(path.name + ".tmp")
    remove_path(tmp)
    write(tmp)
    digest = tree_digest(tmp)
    remove_path(path)
    os.replace(tmp, path)
    return digest


def read_sidecar(checkpoint: Path, state: dict, suffix: str) -> Path | None:
    """The sidecar ``suffix`` of a checkpoint, when the checkpoint names it and its
    digest still matches (None when it names none); a missing or altered sidecar is an
    error that names it."""
    digest = state.get("sidecars", {}).get(suffix)
    if digest is None:
        return None
    path = sidecar_path(checkpoint, suffix)
    if not path.exists():
        raise FileNotFoundError(f"{checkpoint} names its sidecar {path.name}, which is missing")
    if tree_digest(path) != digest:
        raise ValueError(f"{path} does not match the digest its checkpoint {checkpoint.name} recorded: "
                         "it was changed after the run wrote it, and is not read")
    return path


def free_mib(folder: Path) -> float:
    return shutil.disk_usage(folder).free / 2**20


MIN_FREE_MIB = 10.0  # Hydra's config files and log, and one evaluation's CSV and summary


def refuse_full_disk(argv: list[str], what: str) -> None:
    """Exit with a message naming the disk when the directory a command's outputs go to
    (``hydra.run.dir`` / ``hydra.sweep.dir`` on the command line, else the current
    directory, where the default ``outputs/`` lies) has less than ``MIN_FREE_MIB`` free:
    Hydra writes its ``.hydra/`` files before any of SDA's checks, and on a full disk it
    fails there with a bare ``OSError`` and leaves a half-written directory."""
    given = [a.split("=", 1)[1] for a in argv if a.lstrip("+").startswith(("hydra.run.dir=", "hydra.sweep.dir="))]
    folder = Path(given[-1] if given else ".").absolute()
    while not folder.exists():
        folder = folder.parent
    free = free_mib(folder)
    if free < MIN_FREE_MIB:
        sys.exit(f"error: only {free:.1f} MiB free on the disk of {folder}, too little for the {what}'s outputs "
                 f"(at least {MIN_FREE_MIB:.0f} MiB): free some space, or write elsewhere with hydra.run.dir=...")


def write_files_atomically(files: dict[Path, str]) -> None:
    """Write each text to its path as a whole or not at all: every file goes to a
    temporary name first and is renamed only once all were written. On a failure (a full
    disk) nothing of this call is left behind, and the error names the path and the
    free space."""
    written = []
    try:
        for path, text in files.items():
            tmp = Path(path).with_name(Path(path).name + ".tmp")
            written.append(tmp)
            tmp.write_text(text)
        for path in files:
            os.replace(Path(path).with_name(Path(path).name + ".tmp"), path)
    except OSError as err:
        for tmp in written:
            tmp.unlink(missing_ok=True)
        failed = written[-1].with_suffix("") if written else next(iter(files))
        raise OSError(err.errno, f"could not write {failed} ({err.strerror or err}); "
                      f"{free_mib(Path(failed).parent):.1f} MiB free on its disk; nothing of it was kept") from err


@contextlib.contextmanager
def log_files_checked():
    """Raise OSError (naming the file and the free space) after the block when a log file
    of the root logger could not be written: ``logging`` only prints such errors and goes
    on, which would end a run with exit code 0 and an empty log."""
    handlers = [h for h in logging.getLogger().handlers if isinstance(h, logging.FileHandler)]
    failures: list[tuple[str, BaseException | None]] = []
    for handler in handlers:
        handler.handleError = lambda record, h=handler: failures.append((h.baseFilename, sys.exc_info()[1]))
    try:
        yield
        for handler in handlers:
            handler.acquire()
            try:
                handler.flush()
            except OSError as err:
                failures.append((handler.baseFilename, err))
            finally:
                handler.release()
    finally:
        for handler in handlers:
            del handler.handleError  # the class's own again
    if failures:
        path, err = failures[0]
        raise OSError(getattr(err, "errno", None), f"could not write the log {path} ({err}); "
                      f"{free_mib(Path(path).parent):.1f} MiB free on its disk")


def outputs_of_a_run(folder: Path) -> list[Path]:
    """What a fresh start in ``folder`` would lose: checkpoints (``ckpt_*.pt``, snapshots
    included) and a finished evaluation's non-empty files. CSV logs alone do not count:
    without a checkpoint nothing can continue them (``set_aside_stale_logs``); nor do Hydra's own
    ``.hydra`` and log file, or the temporary file of a write that was killed."""
    folder = Path(folder)
    found = sorted((folder / "checkpoints").rglob(f"{PREFIX}*.pt")) if (folder / "checkpoints").is_dir() else []
    found += [folder / name for name in ("episodes.csv", "summary.json")
              if (folder / name).is_file() and (folder / name).stat().st_size > 0]
    return found


def set_aside_stale_logs(folder: Path) -> Path | None:
    """A start that crashed before its first checkpoint left CSV logs that nothing can
    resume: move them to ``csv.stale`` (replacing an older one) so a fresh start gets
    clean curves and the crashed start's rows can still be read. The new location, or
    None when there was nothing to move."""
    logs = Path(folder) / "csv"
    if not logs.is_dir() or outputs_of_a_run(folder):
        return None
    stale = logs.with_name("csv.stale")
    shutil.rmtree(stale, ignore_errors=True)
    logs.rename(stale)
    log.warning("%s holds CSV logs but no checkpoint (an earlier start stopped before its first one): moved them "
                "to %s and starting afresh", folder, stale)
    return stale


# How to go on from a directory that already holds outputs, per kind of run.
CONTINUE_HINT = {"training run": "continue it with resume=true, or start in a fresh directory (hydra.run.dir=...)",
                 "evaluation": "evaluate into a fresh directory (hydra.run.dir=...), or delete it to redo it"}
VERB = {"training run": "train", "evaluation": "evaluate"}


@contextlib.contextmanager
def claim_run_dir(folder, resume: bool, what: str = "training run"):
    """Hold ``folder`` for one process while it runs; refuse a fresh start over a run's
    outputs (a directory without them, e.g. after a crash before the first checkpoint,
    is always restartable)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / LOCK_FILE, "a+") as lock:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise RuntimeError(f"{folder} is in use by another {what} (it holds {folder / LOCK_FILE}); "
                               "wait for it to finish, or choose another directory (hydra.run.dir=...)") from None
        if not resume:
            existing = outputs_of_a_run(folder)
            if existing:
                found = "training run" if any(p.suffix == ".pt" for p in existing) else "evaluation"
                hint = CONTINUE_HINT[found] if found == what else \
                    f"{VERB[what]} into another directory (hydra.run.dir=...); the {found} there is kept"
                raise FileExistsError(f"{folder} already holds the outputs of {with_article(found)} "
                                      f"({', '.join(str(p.relative_to(folder)) for p in existing[:3])}); {hint}")
            set_aside_stale_logs(folder)
        try:
            yield folder
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def resume_wanted(resume, run_dir) -> bool:
    """``resume`` (true, false or "auto") for ``run_dir``: "auto" continues when the run
    directory holds a checkpoint and starts fresh when it holds none."""
    if resume != "auto":
        return bool(resume)
    latest = Checkpoints(Path(run_dir) / "checkpoints").latest()
    log.info("resume=auto: %s", f"continuing from {latest}" if latest else "no checkpoint yet, starting fresh")
    return latest is not None


def resolve_checkpoint(path, option: str = "checkpoint") -> Path:
    """A checkpoint file, or the newest checkpoint of a run directory (``option`` names the
    config key in errors)."""
    if not str(path):
        raise ValueError(f"{option} is empty: give a checkpoint file or a run directory")
    p = Path(path)
    if p.is_dir():
        latest = Checkpoints(p / "checkpoints").latest()
        if latest is None:
            raise FileNotFoundError(f"{option}={path}: no checkpoint under {p / 'checkpoints'}")
        return latest
    return p


def load_checkpoint(path) -> dict:
    """Load a checkpoint safely; one clear error for a missing file and for every file
    that is not an SDA checkpoint (torch's own messages, such as its advice to retry with
    ``weights_only=False``, would mislead a user here)."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint {path} does not exist")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # noqa: BLE001 - any failure to read means "not a checkpoint"
        raise ValueError(f"{path} is not a readable SDA checkpoint (torch.load failed: {type(err).__name__}); "
                         "give a ckpt_*.pt file written by train.py, or its run directory") from None
    if not isinstance(state, dict) or not all(k in state for k in REQUIRED_KEYS):
        raise ValueError(f"{path} is not an SDA checkpoint (it holds no model state, config and frame count); "
                         "give a ckpt_*.pt file written by train.py, or its run directory")
    check_structure(state, path)
    for section, defaults in LEGACY_DEFAULTS.items():
        if section in state["config"]:
            state["config"][section] = copy.deepcopy(defaults) | state["config"][section]
    return state


def with_article(noun: str) -> str:
    """'a str', 'an int', 'an evaluation': ``noun`` with its indefinite article, for a message."""
    return f"{'an' if noun[0] in 'aeiou' else 'a'} {noun}"


def check_structure(state: dict, path) -> None:
    """Refuse a checkpoint whose entries have the wrong type or whose weights are not
    finite, naming the file and the entry: such a file was edited or damaged, and would
    otherwise fail far from its cause (a NaN weight as NaN actions many steps later)."""
    config, frames = state["config"], state["frames"]
    if not isinstance(config, dict):
        raise ValueError(f"checkpoint {path} has a malformed config: it is "
                         f"{with_article(type(config).__name__)}, not a mapping of config sections "
                         "(was it written by train.py?)")
    for section, values in config.items():
        if section in {*LEGACY_DEFAULTS, *STRUCTURAL} and not isinstance(values, dict):
            raise ValueError(f"checkpoint {path} has a malformed config: its {section!r} section is "
                             f"{with_article(type(values).__name__)}, not a mapping of settings "
                             "(was it written by train.py?)")
    if not isinstance(frames, int) or isinstance(frames, bool) or frames < 0:
        raise ValueError(f"checkpoint {path} has a malformed frame count {frames!r}: not a whole number >= 0")
    for entry in ("model", "adapter"):
        weights = state.get(entry)
        bad = [k for k, w in weights.items() if isinstance(w, torch.Tensor) and w.is_floating_point()
               and not bool(torch.isfinite(w).all())] if isinstance(weights, dict) else []
        if bad:
            raise ValueError(f"checkpoint {path} holds weights that are not finite (NaN or inf) in its {entry!r} "
                             f"entry: {len(bad)} tensor(s), e.g. {bad[:2]}; the run diverged or the file is damaged")


# Settings that change the network's shape or meaning; None: the whole section. Noise,
# reward and PPO settings may change (fine-tuning with noise is one of the paper's tests).
STRUCTURAL = {
    "model": None,
    "transforms": ("traj_length", "traj_frame", "traj_window"),
    "env": ("cameras", "depth_width", "depth_height", "hfov_deg", "max_depth"),
}
STAGE2_STRUCTURAL = {**STRUCTURAL, "stage2": ("history", "history_inputs", "width", "depth")}
# Settings of a structural section that change how a network computes, not its weights:
# a float32 checkpoint runs under bfloat16 and back (model.cnn_precision=auto picks per machine).
COMPUTE_ONLY = {"model": {"cnn_precision"}}


def config_differences(saved: dict, current: dict, structural: dict = STRUCTURAL) -> list[str]:
    """'section.key: checkpoint X, config Y' for every structural setting that differs."""
    diffs = []
    for section, keys in structural.items():
        old, new = saved.get(section, {}), current.get(section, {})
        for key in keys or sorted((set(old) | set(new)) - COMPUTE_ONLY.get(section, set())):
            if old.get(key) != new.get(key):
                diffs.append(f"{section}.{key}: checkpoint {old.get(key)!r}, config {new.get(key)!r}")
    return diffs


def check_compatible(saved: dict, current: dict, path, structural: dict = STRUCTURAL) -> None:
    diffs = config_differences(saved, current, structural)
    if diffs:
        raise ValueError(f"checkpoint {path} was trained with a different model: " + "; ".join(diffs))


def frames_of(path: Path) -> int:
    """The frames a checkpoint or snapshot holds, read from its name (``ckpt_<frames>.pt``)."""
    return int(Path(path).stem[len(PREFIX):])


def newest_frames(run_dir) -> int:
    """Frames of a run directory's newest checkpoint (0: none yet)."""
    latest = Checkpoints(Path(run_dir) / "checkpoints").latest()
    return frames_of(latest) if latest else 0


def finalize(run_dir) -> Path:
    """Keep only the newest checkpoint of a finished run, without its optimiser state
    (about a third of the file): what a finished run keeps for good. Evaluation and stage 2 load it
    as before; ``resume=true`` on it is a no-op at the same budget, and an error that
    points to ``init_from`` at a larger one."""
    checkpoints = Checkpoints(Path(run_dir) / "checkpoints", keep=1)
    found = checkpoints.load_latest()
    if found is None:
        raise FileNotFoundError(f"{run_dir}: no checkpoint under {checkpoints.folder} to finalize")
    path, state = found
    for key in ("optimizer", "sidecars", "interrupted"):
        state.pop(key, None)
    state["finalized"] = True
    saved = checkpoints.save(state, int(state["frames"]))  # replaces the same name atomically
    for sidecar in saved.parent.glob(f"{saved.stem}.*"):
        if sidecar != saved:
            remove_path(sidecar)
    return saved


def main(argv=None):
    import argparse

    parser = argparse.ArgumentParser(prog="python -m sda.checkpoint", description=__doc__.split("\n\n")[0])
    parser.add_argument("command", choices=("frames", "finalize"),
                        help="frames: print the newest checkpoint's frames; finalize: keep the newest, weights only")
    parser.add_argument("run_dir", nargs="+")
    args = parser.parse_args(argv)
    for run_dir in args.run_dir:
        print(newest_frames(run_dir) if args.command == "frames" else finalize(run_dir))


if __name__ == "__main__":
    main()
