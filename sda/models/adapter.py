"""Stage-2 adapter psi: z_hat_t = psi(x_{t-N:t-1}, a_{t-N:t-1}).

Alternating temporal and feature MLPs, MLP-Mixer style (the paper: "alternating spatial
and temporal MLP layers"): each block first mixes across the N time steps (one MLP per
feature channel, shared), then across features (one MLP per step, shared), each behind a
LayerNorm and a residual connection. The history is then averaged over time and projected
to the latent size of z. With ``precision="bfloat16"`` it computes under bfloat16 autocast
(in collection, training and evaluation alike) and returns a float32 z_hat.
"""

from __future__ import annotations

import torch
from torch import nn

from sda.models.encoders import computing_in


class MixerBlock(nn.Module):
    def __init__(self, steps: int, width: int, expansion: int = 2):
        super().__init__()
        self.time_norm = nn.LayerNorm(width)
        self.time_mlp = nn.Sequential(nn.Linear(steps, expansion * steps), nn.GELU(),
                                      nn.Linear(expansion * steps, steps))
        self.feature_norm = nn.LayerNorm(width)
        self.feature_mlp = nn.Sequential(nn.Linear(width, expansion * width), nn.GELU(),
                                         nn.Linear(expansion * width, width))

    def forward(self, x):  # (..., steps, width)
        x = x + self.time_mlp(self.time_norm(x).transpose(-1, -2)).transpose(-1, -2)
        return x + self.feature_mlp(self.feature_norm(x))


class Adapter(nn.Module):
    def __init__(self, history: int, feature_dim: int, action_dim: int = 2, latent_dim: int = 128,
                 width: int = 128, depth: int = 2, inputs: tuple[str, ...] = ("perception",),
                 precision: str = "auto"):
        super().__init__()
        if history < 1 or depth < 1 or width < 1:
            raise ValueError(f"adapter needs history, depth and width >= 1, got {history}, {depth}, {width}")
        self.history, self.feature_dim, self.action_dim = history, feature_dim, action_dim
        self.precision = precision  # a key of PRECISIONS
        self.inputs = tuple(inputs)  # the per-step features it reads, concatenated in this order (their names)
        self.embed = nn.Linear(feature_dim + action_dim, width)
        self.blocks = nn.Sequential(*[MixerBlock(history, width) for _ in range(depth)])
        self.norm = nn.LayerNorm(width)
        self.out = nn.Linear(width, latent_dim)

    def forward(self, features: torch.Tensor, actions: torch.Tensor) -> torch.Tensor:
        """features (..., N, F) and actions (..., N, A), oldest first -> z_hat (..., latent)."""
        if features.shape[-2] != self.history or actions.shape[-2] != self.history:
            raise ValueError(f"adapter expects histories of {self.history} steps, got features "
                             f"{tuple(features.shape)} and actions {tuple(actions.shape)}")
        with computing_in(self.precision, features.device):
            x = self.blocks(self.embed(torch.cat([features, actions], dim=-1)))
            z_hat = self.out(self.norm(x).mean(dim=-2))
        return z_hat.float()
