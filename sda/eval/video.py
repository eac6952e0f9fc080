"""Top-down videos and pictures of episodes (no GL): scene, robot and its field of view,
humanoids and the target's trajectory, the detector's state and the step's behaviour label.

    scene, frames = record_policy_episode(env, policy, episode_id=3)   # sda.envs.recording
    write_video(scene, frames, "episode3.gif", hfov_deg=sim.cfg.hfov_deg)
"""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np
from matplotlib.figure import Figure

from sda.envs.recording import paint_frames
from sda.envs.render import Frame, draw_frame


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
