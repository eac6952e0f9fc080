"""Perception and trajectory encoders (plain torch modules; nothing here knows MuJoCo)."""

from __future__ import annotations

import functools
import logging
import math
import os

import torch
from torch import nn
from torchrl.modules import GRUModule, LSTMModule


class ResidualBlock(nn.Module):
    def __init__(self, channels: int):
        super().__init__()
        self.conv1 = nn.Conv2d(channels, channels, 3, padding=1)
        self.conv2 = nn.Conv2d(channels, channels, 3, padding=1)

    def forward(self, x):
        return torch.relu(x + self.conv2(torch.relu(self.conv1(x))))


def channels_last_under_autograd(module, inputs, output: torch.Tensor) -> torch.Tensor:
    return output.contiguous(memory_format=torch.channels_last) if torch.is_grad_enabled() else output


log = logging.getLogger(__name__)

# ``model.cnn_precision`` and ``stage2.adapter_precision`` -> the dtype the perception
# encoder or the adapter computes in (None: float32, no autocast). bfloat16 runs that one
# module under torch.autocast: the weights, the optimiser and everything outside it (the
# recurrent core, the heads, the losses) stay float32, so a checkpoint is the same
# whatever precision trained it. "auto" (the default) is bfloat16 where the device
# computes it natively, where it measured faster (CPUs with AMX or AVX512-BF16, CUDA GPUs
# with bfloat16), and float32 elsewhere, decided per device where the module runs;
# SDA_AUTO_PRECISION=float32|bfloat16 overrides that choice.
PRECISIONS = {"auto": "auto", "float32": None, "bfloat16": torch.bfloat16}
AUTO_OVERRIDE = "SDA_AUTO_PRECISION"


def native_bfloat16_cpu() -> bool:
    """Whether this CPU computes bfloat16 natively in a way torch and oneDNN may use: AMX
    tiles or AVX512-BF16 instructions. Measured faster than float32 there (an AMX Xeon:
    PPO's learner 1.3x at 1 thread; an AVX512-BF16 AMD EPYC: stage 1 1.13x and stage 2
    1.2x end to end); without them bfloat16 is emulated, 1.9x slower on an AVX2 CPU
    (docs/benchmarks.md). ``ATEN_CPU_CAPABILITY`` / ``ONEDNN_MAX_CPU_ISA`` holding torch to
    older kernels rule it out."""
    isa = os.environ.get("ONEDNN_MAX_CPU_ISA", "ALL").upper()
    return bool((torch.cpu._is_amx_tile_supported() or torch.cpu._is_avx512_bf16_supported())
                and torch.ops.mkldnn._is_mkldnn_bf16_supported()
                and torch.backends.cpu.get_cpu_capability() not in ("DEFAULT", "AVX2")
                and (isa == "ALL" or "BF16" in isa or "AMX" in isa))


@functools.cache
def auto_bfloat16(device_type: str) -> bool:
    """Whether ``precision="auto"`` computes in bfloat16 on ``device_type``: a CUDA GPU that
    supports it or a CPU that computes it natively (``native_bfloat16_cpu``), unless
    ``SDA_AUTO_PRECISION`` names the precision. Logged once per device type."""
    forced = os.environ.get(AUTO_OVERRIDE, "")
    if forced:
        if forced not in ("float32", "bfloat16"):
            raise ValueError(f"{AUTO_OVERRIDE}={forced!r}: give float32 or bfloat16 (or leave it unset)")
        chosen, why = forced == "bfloat16", f"set by {AUTO_OVERRIDE}"
    elif device_type == "cuda":
        chosen, why = torch.cuda.is_available() and torch.cuda.is_bf16_supported(), "CUDA"
    elif device_type == "cpu":
        chosen = native_bfloat16_cpu()
        why = f"CPU capability {torch.backends.cpu.get_cpu_capability()}, native bfloat16 {chosen}"
    else:
        chosen, why = False, device_type
    log.info("precision auto on %s: %s (%s)", device_type, "bfloat16" if chosen else "float32", why)
    return chosen


@torch.compiler.assume_constant_result
def compute_dtype(precision: str, device: torch.device) -> torch.dtype | None:
    """The dtype a module set to ``precision`` (a key of PRECISIONS) computes in on ``device``.
    Fixed for a process (the device's capability and ``SDA_AUTO_PRECISION``), so
    ``torch.compile`` takes it as a constant instead of breaking the graph at the cached,
    logging ``auto_bfloat16`` (benchmarks/compile_encoder.py)."""
    dtype = PRECISIONS[precision]
    if dtype == "auto":
        return torch.bfloat16 if auto_bfloat16(device.type) else None
    return dtype


def computing_in(precision: str, device: torch.device):
    """The autocast context of one module's forward at ``precision`` on ``device``, or no
    autocast at all where that is float32 (bit for bit as without the setting)."""
    dtype = compute_dtype(precision, device)
    return torch.autocast(device.type, dtype=dtype, enabled=dtype is not None)


# model.detector: how the detector's boxes reach the perception encoder. "boxes": the five
# numbers per camera beside the CNN's features (ours); "box_image": a filled-box image per
# camera at the depth resolution, stacked with the depth images as CNN channels (Habitat's
# training command: humanoid_detector_sensor return_image=True, is_return_image_bbox=True).
DETECTORS = ("boxes", "box_image")


def box_image(bbox: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """(..., cameras, 5) boxes ``[x1, y1, x2, y2, visible]`` in image fractions -> (...,
    cameras, height, width) images, 1 on the pixels whose centre is inside a visible box
    (exactly the pixels the box was taken from: ``sda.transforms.detector``), else 0."""
    rows = (torch.arange(height, device=bbox.device, dtype=bbox.dtype) + 0.5) / height
    cols = (torch.arange(width, device=bbox.device, dtype=bbox.dtype) + 0.5) / width
    x1, y1, x2, y2, visible = (bbox[..., k, None] for k in range(5))
    inside_rows = (rows >= y1) & (rows < y2)
    inside_cols = (cols >= x1) & (cols < x2)
    mask = inside_rows[..., :, None] & inside_cols[..., None, :] & (visible[..., None] > 0.5)
    return mask.to(bbox.dtype)


class PerceptionEncoder(nn.Module):
    """A small ResNet over the depth cameras (stacked as channels) plus the detector boxes.

    Trained from scratch, as in the paper, but sized for CPU training: two stride-2 stages
    with one residual block each. Under autograd the first conv's output is made
    channels-last, so oneDNN runs the rest of the CNN, and its backward pass (most of a PPO
    update), in that layout: about 40 % faster on CPU. Without autograd (collection,
    evaluation) nothing changes, so those stay bit-for-bit what they were; the weights
    keep the default layout (TorchRL's distributed weight sends need contiguous tensors).

    ``precision="bfloat16"`` computes the encoder under bfloat16 autocast, in collection,
    training and evaluation alike (so PPO's behaviour and trained policies agree), and
    returns float32 features. It pays where bfloat16 is native (``native_bfloat16_cpu``:
    AMX or AVX512-BF16 CPUs) and on GPUs; elsewhere it is emulated and slower, which is
    why the default ``"auto"`` only takes it there.

    ``detector`` (a name of DETECTORS) says whether the boxes enter as numbers beside the
    CNN's features or as filled-box images beside the depth images.
    """

    def __init__(self, cameras: int, height: int, width: int, channels: int, out_dim: int, boxes: int,
                 precision: str = "auto", detector: str = "boxes"):
        super().__init__()
        self.precision, self.detector = precision, detector
        images = 2 * cameras if detector == "box_image" else cameras
        self.cnn, flat = self.backbone(images, height, width, channels)
        first_conv = next(m for m in self.cnn.modules() if isinstance(m, nn.Conv2d))
        first_conv.register_forward_hook(channels_last_under_autograd)
        numbers = boxes * cameras if detector == "boxes" else 0
        self.head = nn.Sequential(nn.Linear(flat + numbers, out_dim), nn.ReLU())

    @staticmethod
    def backbone(cameras: int, height: int, width: int, channels: int) -> tuple[nn.Sequential, int]:
        """The CNN, depth images to a flat vector, and that vector's size."""
        c1, c2 = channels, 2 * channels
        cnn = nn.Sequential(
            nn.Conv2d(cameras, c1, 3, stride=2, padding=1), nn.ReLU(), ResidualBlock(c1),
            nn.Conv2d(c1, c2, 3, stride=2, padding=1), nn.ReLU(), ResidualBlock(c2),
            nn.Flatten(),
        )
        return cnn, c2 * math.ceil(math.ceil(height / 2) / 2) * math.ceil(math.ceil(width / 2) / 2)

    def forward(self, depth: torch.Tensor, bbox: torch.Tensor) -> torch.Tensor:
        lead = depth.shape[:-3]
        if self.detector == "box_image":
            depth = torch.cat([depth, box_image(bbox, *depth.shape[-2:])], dim=-3)
        with computing_in(self.precision, depth.device):
            x = self.cnn(depth.reshape(-1, *depth.shape[-3:]))
            if self.detector == "boxes":
                x = torch.cat([x, bbox.reshape(-1, bbox.shape[-2] * bbox.shape[-1]).to(x.dtype)], dim=-1)
            features = self.head(x)
        return features.float().reshape(*lead, -1)


class BasicBlock(nn.Module):
    """ResNet's basic block with GroupNorm, as habitat-baselines' ``resnet18`` builds it."""

    def __init__(self, inputs: int, channels: int, stride: int, groups: int):
        super().__init__()
        self.body = nn.Sequential(
            nn.Conv2d(inputs, channels, 3, stride=stride, padding=1, bias=False), nn.GroupNorm(groups, channels),
            nn.ReLU(), nn.Conv2d(channels, channels, 3, padding=1, bias=False), nn.GroupNorm(groups, channels))
        self.shortcut = nn.Identity() if stride == 1 and inputs == channels else nn.Sequential(
            nn.Conv2d(inputs, channels, 1, stride=stride, bias=False), nn.GroupNorm(groups, channels))

    def forward(self, x):
        return torch.relu(self.body(x) + self.shortcut(x))


class ResNet18Encoder(PerceptionEncoder):
    """Habitat's perception (``model=habitat``): habitat-baselines' ResNetEncoder with the
    ``resnet18`` backbone, ``channels`` base planes (Habitat: 32) and GroupNorm of half as
    many groups, then its compression to about 2,048 features and a linear layer with the
    boxes. One deviation: Habitat halves its 256 px images first (average pooling); ours are
    32x24 and keep every pixel, so the 7x7 stem and the four stages leave 1x1 cells.
    Everything but the backbone (precision, layout, the head) is PerceptionEncoder's."""

    COMPRESSED = 2048  # habitat-baselines' after_compression_flat_size

    @classmethod
    def backbone(cls, cameras: int, height: int, width: int, channels: int) -> tuple[nn.Sequential, int]:
        groups = max(channels // 2, 1)
        layers = [nn.Conv2d(cameras, channels, 7, stride=2, padding=3, bias=False), nn.GroupNorm(groups, channels),
                  nn.ReLU(), nn.MaxPool2d(3, stride=2, padding=1)]
        inputs = channels
        for stage, stride in enumerate((1, 2, 2, 2)):
            planes = channels * 2**stage
            layers += [BasicBlock(inputs, planes, stride, groups), BasicBlock(planes, planes, 1, groups)]
            inputs = planes
        resnet = nn.Sequential(*layers)
        with torch.no_grad():
            cells = math.prod(resnet(torch.zeros(1, cameras, height, width)).shape[-2:])
        compressed = round(cls.COMPRESSED / cells)
        cnn = nn.Sequential(resnet, nn.Conv2d(inputs, compressed, 3, padding=1, bias=False),
                            nn.GroupNorm(1, compressed), nn.ReLU(), nn.Flatten())
        return cnn, compressed * cells


class MLPTrajectoryEncoder(nn.Module):
    """mu: a 3-layer MLP over the flattened last N humanoid positions (the paper's)."""

    def __init__(self, length: int, hidden: int, latent: int):
        super().__init__()
        self.net = self.mlp(2 * length, hidden, latent)

    @staticmethod
    def mlp(inputs: int, hidden: int, latent: int) -> nn.Sequential:
        return nn.Sequential(nn.Linear(inputs, hidden), nn.ReLU(), nn.Linear(hidden, hidden), nn.ReLU(),
                             nn.Linear(hidden, latent))

    def forward(self, traj: torch.Tensor) -> torch.Tensor:
        return self.net(traj)


class TransformerTrajectoryEncoder(nn.Module):
    """mu as a Transformer encoder over the N positions (tokens), mean-pooled."""

    def __init__(self, length: int, hidden: int, latent: int, d_model: int = 64, layers: int = 2, heads: int = 4):
        super().__init__()
        self.embed = nn.Linear(2, d_model)
        self.position = nn.Parameter(torch.zeros(length, d_model))
        layer = nn.TransformerEncoderLayer(d_model, heads, dim_feedforward=hidden, batch_first=True, dropout=0.0)
        self.encoder = nn.TransformerEncoder(layer, layers, enable_nested_tensor=False)
        self.out = nn.Linear(d_model, latent)

    def forward(self, traj: torch.Tensor) -> torch.Tensor:
        lead = traj.shape[:-1]
        tokens = self.embed(traj.reshape(-1, traj.shape[-1] // 2, 2)) + self.position
        return self.out(self.encoder(tokens).mean(dim=1)).reshape(*lead, -1)


# Extension points (``model.perception``, ``model.traj_encoder``, ``model.core``): name ->
# class. A perception encoder takes (cameras, height, width, channels, output size, boxes,
# precision) and maps depth and boxes to features; a trajectory encoder takes (trajectory
# length, hidden width, latent size) and maps (..., 2N) to (..., latent); a core is a
# TorchRL recurrent module built with (input_size, hidden_size, num_layers, in_key, out_key).
PERCEPTION = {"small": PerceptionEncoder, "resnet18": ResNet18Encoder}
TRAJ_ENCODERS = {"mlp": MLPTrajectoryEncoder, "transformer": TransformerTrajectoryEncoder}
CORES = {"lstm": LSTMModule, "gru": GRUModule}
