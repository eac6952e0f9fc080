# SDA stage 1: trajectory latent z from a 3-layer MLP (see sda/models/config.py).
privileged: traj
traj_encoder: mlp
latent_dim: 128
core: lstm
