# Habitat 3.0's social-navigation policy network (habitat-baselines' social-nav config, which
# the paper follows): a ResNet-18 over depth (32 base planes, GroupNorm, compressed to ~2,048
# features), a linear layer to 512 and a 2-layer LSTM of 512; SDA's latent as in model=sda.
# With algo=habitat: the paper's training settings. Sized for GPUs: on a CPU it trains at a
# fraction of model=sda's frames/s (docs/benchmarks.md).
defaults:
  - sda
  - _self_
perception: resnet18
cnn_channels: 32
perception_dim: 512
hidden_size: 512
core_layers: 2
