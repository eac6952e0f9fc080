"""Adapters from the simulator to gymnasium and TorchRL (no task logic here).

The TorchRL names load on first use, so ``import sda`` (which registers the gymnasium ids
through ``sda.envs.registration``) imports neither torch nor MuJoCo.
"""

from importlib import import_module

__all__ = ["SocialNavTorchEnv", "base_env", "make_torchrl_env"]


def __getattr__(name: str):
    if name in __all__:
        return getattr(import_module("sda.envs.torchrl_env"), name)
    raise AttributeError(f"module 'sda.envs' has no attribute {name!r}")
