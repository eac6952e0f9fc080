"""SDA: Social Dynamics Adaptation for social navigation, on MuJoCo and TorchRL.

Importing the package registers the gymnasium ids (``sda/SocialNav-v0`` and one per env
preset) and imports neither torch, TorchRL nor MuJoCo: they load with what uses them.
"""

from importlib.metadata import PackageNotFoundError, version

from sda.envs.registration import ENV_ID, register_envs

register_envs()

try:
    __version__ = version("sda")
except PackageNotFoundError:  # a checkout on sys.path, not installed
    __version__ = "unknown"

__all__ = ["ENV_ID", "__version__"]
