"""SDA: Social Dynamics Adaptation for social navigation, on MuJoCo and TorchRL.

Importing the package registers the gymnasium id ``sda/SocialNav-v0``.
"""

from importlib.metadata import PackageNotFoundError, version

from sda.envs.gym_env import ENV_ID, register_envs

register_envs()

try:
    __version__ = version("sda")
except PackageNotFoundError:  # a checkout on sys.path, not installed
    __version__ = "unknown"

__all__ = ["ENV_ID", "__version__"]
