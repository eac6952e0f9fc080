"""TensorDict transforms that turn the simulator's raw signals into what policies see."""

from sda.transforms.detector import HumanoidDetector

__all__ = ["HumanoidDetector"]
