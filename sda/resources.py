"""Where the configs live, read without Hydra, and what this machine can hold (the bottom
layer: it imports nothing of SDA).

A checkout keeps the Hydra configs in its top-level ``conf/`` and the sweep files in
``sweeps/``; an installed wheel carries both inside the package (``sda/conf``,
``sda/sweeps``: pyproject.toml maps them there at build time). ``env_preset`` reads one
``conf/env/NAME.yaml`` the way Hydra composes it, so the gymnasium ids of the presets
and the Hydra presets come from the same file and cannot drift apart.
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf

SUB_ENV_MIB = 2.5  # resident memory of one simulated sub-env (benchmarks/sim_speed.py, docs/benchmarks.md)


def available_mib() -> float | None:
    """The memory the kernel says new allocations can get (``MemAvailable``), or None."""
    try:
        for line in open("/proc/meminfo"):
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return None


def check_memory(key: str, sub_envs: int) -> None:
    """Refuse, naming ``key``, a number of sub-envs whose simulators alone would not fit in
    this machine's available memory (they would swap or be killed, after minutes of building)."""
    check_fits(key, sub_envs * SUB_ENV_MIB,
               f"{sub_envs:,} sub-envs in this process ({SUB_ENV_MIB} MiB of simulator memory each)")


def check_fits(key: str, need_mib: float, what: str) -> None:
    """Refuse, naming ``key``, what needs ``need_mib`` when this machine has less available
    (the allocator's own error, or the OOM killer, would not say which setting asked)."""
    free = available_mib()
    if free is not None and need_mib > free:
        raise ValueError(f"{key} asks for {what}, about {need_mib / 1024:,.1f} GiB, and "
                         f"{free / 1024:,.1f} GiB are available")


def config_dirs() -> tuple[Path, Path]:
    """(the Hydra config folder, the sweep files' folder): a checkout's, else the wheel's."""
    checkout = Path(__file__).resolve().parents[1]
    if (checkout / "conf" / "config.yaml").is_file() and (checkout / "sweeps").is_dir():
        return checkout / "conf", checkout / "sweeps"
    package = Path(__file__).resolve().parent
    return package / "conf", package / "sweeps"


def env_preset(name: str) -> dict:
    """The settings of ``conf/env/NAME.yaml``, with the presets of its defaults list (same
    group, in order, ``_self_`` last as Hydra does) merged under its own keys; a sub-group
    entry (``reward: sda``, or ``override reward: habitat``) puts ``conf/env/reward/sda.yaml``
    under ``reward``, replacing what an earlier entry chose there."""
    node = _env_file(Path(f"{name}.yaml"), f"env preset {name!r}")
    merged = OmegaConf.create()
    for entry in node.pop("defaults", []):
        if isinstance(entry, dict):
            (key, choice), = entry.items()
            group = key.removeprefix("override ").strip()
            merged[group] = _env_file(Path(group) / f"{choice}.yaml", f"env/{group} preset {choice!r}")
        elif entry != "_self_":
            merged = OmegaConf.merge(merged, env_preset(entry))
    return OmegaConf.to_container(OmegaConf.merge(merged, node))


def _env_file(relative: Path, what: str) -> dict:
    """One YAML file under ``conf/env`` as a dict (empty for a file of comments only)."""
    path = config_dirs()[0] / "env" / relative
    if not path.is_file():
        known = sorted(p.stem for p in path.parent.glob("*.yaml"))
        raise ValueError(f"{what} does not exist; known presets: {known}")
    return OmegaConf.to_container(OmegaConf.load(path)) or {}
