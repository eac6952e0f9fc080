"""The command lines of ``sda-train`` and ``sda-eval``: ``--help`` from the config files
alone, in a fraction of a second (the full commands import torch, TorchRL and MuJoCo,
several seconds on a laptop, before Hydra prints the same text; the entry points
``sda.train.__main__`` and ``sda.eval.__main__`` ask here first), and the one way to
start either as a subprocess (``train_command``, ``eval_command``: the benchmarks).
"""

from __future__ import annotations

import gc
import importlib
import sys

from omegaconf import OmegaConf

from sda.resources import config_dirs

HELP_FLAGS = ("--help", "-h")


def train_command(*overrides: str, processes: int = 1) -> list[str]:
    """One training run with this interpreter; ``processes`` > 1: that many DD-PPO ranks
    on this machine under torchrun (``torch.distributed.run --standalone``)."""
    if processes > 1:
        return [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={processes}",
                "-m", "sda.train", *overrides]
    return [sys.executable, "-m", "sda.train", *overrides]


def eval_command(*overrides: str) -> list[str]:
    """One evaluation with this interpreter."""
    return [sys.executable, "-m", "sda.eval", *overrides]


def run_command(config_name: str, module: str) -> None:
    """Answer ``--help`` for ``config_name``, else run ``module``'s ``main`` (imported only
    then, by name: this module imports nothing of training or evaluation)."""
    if print_help(config_name):
        return
    try:
        importlib.import_module(module).main()
    finally:
        # Everything is written and closed by now. Frozen, the objects torch, TorchRL and
        # the simulator leave are skipped by the interpreter's garbage collections at exit,
        # which took 2.4 s after each training run (AMD EPYC, 2 cores; 0.35 s frozen).
        gc.freeze()


def print_help(config_name: str) -> bool:
    """Print the command's help and return True when the command line asks only for it."""
    args = sys.argv[1:]
    if not args or args[0] not in HELP_FLAGS or len(args) > 1:
        return False
    print(help_text(config_name))
    return True


def help_text(config_name: str) -> str:
    """Hydra's ``--help`` for a primary config: its ``hydra.help.template`` with
    ``$APP_CONFIG_GROUPS`` listed as Hydra lists them (every group but Hydra's own, its
    options sorted, one line per group; the sweep files are the ``sweep`` group)."""
    conf, sweeps = config_dirs()
    template = OmegaConf.load(conf / f"{config_name}.yaml").hydra.help.template
    groups: dict[str, list[str]] = {"sweep": [p.stem for p in sweeps.glob("*.yaml")]}
    for path in conf.rglob("*.yaml"):
        group = path.parent.relative_to(conf).as_posix()
        if group != "." and not group.startswith("hydra"):
            groups.setdefault(group, []).append(path.stem)
    listing = "\n".join(f"{group}: {', '.join(sorted(options))}" for group, options in sorted(groups.items()))
    return template.replace("$APP_CONFIG_GROUPS", listing + "\n")
