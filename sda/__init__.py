"""SDA: Social Dynamics Adaptation for social navigation, on MuJoCo and TorchRL.

Importing the package registers the gymnasium id ``sda/SocialNav-v0``.
"""

from sda.envs.gym_env import ENV_ID, register_envs

register_envs()

__all__ = ["ENV_ID"]
