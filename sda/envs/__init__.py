"""Adapters from the simulator to gymnasium and TorchRL (no task logic here)."""

from sda.envs.torchrl_env import SocialNavTorchEnv, make_torchrl_env

__all__ = ["SocialNavTorchEnv", "make_torchrl_env"]
