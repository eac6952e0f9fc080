"""Where the configs live, read without Hydra (the bottom layer: it imports nothing of SDA).

A checkout keeps the Hydra configs in its top-level ``conf/`` and the sweep files in
``sweeps/``; an installed wheel carries both inside the package (``sda/conf``,
``sda/sweeps``: pyproject.toml maps them there at build time). ``env_preset`` reads one
``conf/env/NAME.yaml`` the way Hydra composes it, so the gymnasium ids of the presets
and the Hydra presets come from the same file and cannot drift apart.
"""

from __future__ import annotations

from pathlib import Path

from omegaconf import OmegaConf


def config_dirs() -> tuple[Path, Path]:
    """(the Hydra config folder, the sweep files' folder): a checkout's, else the wheel's."""
    checkout = Path(__file__).resolve().parents[1]
    if (checkout / "conf" / "config.yaml").is_file() and (checkout / "sweeps").is_dir():
        return checkout / "conf", checkout / "sweeps"
    package = Path(__file__).resolve().parent
    return package / "conf", package / "sweeps"


def env_preset(name: str) -> dict:
    """The settings of ``conf/env/NAME.yaml``, with the presets of its defaults list (same
    group, in order, ``_self_`` last as Hydra does) merged under its own keys."""
    path = config_dirs()[0] / "env" / f"{name}.yaml"
    if not path.is_file():
        known = sorted(p.stem for p in path.parent.glob("*.yaml"))
        raise ValueError(f"env preset {name!r} does not exist; known presets: {known}")
    node = OmegaConf.to_container(OmegaConf.load(path))
    merged: dict = {}
    for entry in node.pop("defaults", []):
        if entry != "_self_":
            merged |= env_preset(entry)
    return merged | node
