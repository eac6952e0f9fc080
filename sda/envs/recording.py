"""Episodes recorded as top-down frames (no GL) and drawn: for evaluation videos, the
held-out videos training logs and the README's strip. Any TorchRL policy, scripted or
trained, acting deterministically; one frame is drawn by ``sda.envs.render``.

    scene, frames = record_policy_episode(env, policy, episode_id=3)
    images = paint_frames(scene, frames, hfov_deg=90.0)   # (H, W, 3) uint8 arrays
    write_video(scene, frames, "episode3.gif", hfov_deg=sim.cfg.hfov_deg)
"""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import torch
from matplotlib.figure import Figure
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp

from sda.envs.render import Frame, FramePainter, draw_frame, sim_frame
from sda.envs.torchrl_env import base_env


def _frame(sim, td, step: int) -> Frame:
    """Sub-env 0's frame, sensing from ``td``."""
    return sim_frame(sim, step, td["hit_id"][0], td["behaviour"][0], td["depth"][0, 0].numpy().copy())


@torch.no_grad()
def record_policy_episode(env, policy, episode_id: int, every: int = 5, max_steps: int | None = None):
    """Run episode ``episode_id`` in sub-env 0 of a (transformed) TorchRL env, acting
    deterministically. Returns the episode's scene and its frames (every ``every``-th step
    and the last), stopping at the episode's end or after ``max_steps`` steps."""
    base = base_env(env)
    base.queue_episodes([episode_id])
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        td = env.reset()
        scene = base.sim.worlds[0].scene
        frames, step = [], 0
        while True:
            if step % every == 0:
                frames.append(_frame(base.sim, td, step))
            out = env.step(policy(td))
            step += 1
            if out["next", "done"][0].item() or step == max_steps:
                frames.append(_frame(base.sim, out["next"], step))
                return scene, frames
            td = env.maybe_reset(step_mdp(out))


def paint_frames(scene, frames: list[Frame], hfov_deg: float = 90.0, max_depth: float = 10.0) -> list[np.ndarray]:
    """The frames as RGB images: the top-down view with the target's trail so far, and
    beside it the egocentric depth when the frames carry it (grey: near is dark; scaled to
    the episode's largest reading, metres or the normalised [0, 1])."""
    with_depth = all(f.depth is not None for f in frames)
    top = max((float(f.depth.max()) for f in frames), default=1.0) if with_depth else 1.0
    painter = FramePainter(scene, with_depth, hfov_deg, max_depth, depth_top=top)
    trail = np.array([f.humans[0] for f in frames])
    return [painter.paint(frame, trail[: i + 1]) for i, frame in enumerate(frames)]


def write_strip(scene, frames: list[Frame], path, steps: list[int], hfov_deg: float = 90.0,
                max_depth: float = 10.0) -> Path:
    """One picture of a few moments of an episode side by side (a PNG, small enough for a
    README): the top-down view at the recorded frame nearest each of ``steps``, with the
    target's trail up to it."""
    path = Path(path)
    recorded = np.array([f.step for f in frames])
    chosen = [int(np.abs(recorded - s).argmin()) for s in steps]
    trail = np.array([f.humans[0] for f in frames])
    height = 3 * scene.size[1] / scene.size[0] + 0.5
    fig = Figure(figsize=(3 * len(chosen), height), dpi=80)
    for ax, i in zip(fig.subplots(1, len(chosen), squeeze=False)[0], chosen):
        draw_frame(ax, scene, frames[i], trail[: i + 1], hfov_deg, max_depth)
        ax.title.set_fontsize(8)
    fig.tight_layout()
    fig.savefig(path)
    return path


def write_video(scene, frames: list[Frame], path, hfov_deg: float = 90.0, max_depth: float = 10.0,
                fps: int = 10) -> Path:
    """Write ``frames`` as a GIF (or any format imageio infers from ``path``): the top-down
    view, and beside it the egocentric depth when the frames carry it (grey: near is dark;
    scaled to the episode's largest reading, metres or the normalised [0, 1])."""
    path = Path(path)
    images = paint_frames(scene, frames, hfov_deg, max_depth)
    imageio.mimsave(path, images, duration=1000 / fps, loop=0)
    return path
