# SDA stage 1: trajectory latent z from a 3-layer MLP (see sda/models/config.py).
# Every value is ModelConfig's default; model=habitat builds on this file.
