"""Top-down videos of episodes (no GL): scene, robot and its field of view, humanoids and
the target's trajectory, the detector's state and the step's behaviour label.

    scene, frames = record_policy_episode(env, policy, episode_id=3)   # any TorchRL policy
    write_video(scene, frames, "episode3.gif", hfov_deg=sim.cfg.hfov_deg)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import imageio.v2 as imageio
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
from matplotlib.patches import Circle, Rectangle, Wedge  # noqa: E402
from torchrl.envs.utils import ExplorationType, set_exploration_type, step_mdp  # noqa: E402

from sda.envs.torchrl_env import base_env  # noqa: E402
from sda.sim.metrics import BEHAVIOURS  # noqa: E402
from sda.sim.raycast import HIT_HUMANOID  # noqa: E402
from sda.sim.world import HUMAN_RADIUS, ROBOT_RADIUS  # noqa: E402


@dataclass
class Frame:
    step: int
    robot_pose: np.ndarray
    humans: np.ndarray
    target_visible: bool
    behaviour: int
    depth: np.ndarray | None = None  # the first camera's depth image as the policy saw it



def _frame(sim, td, step: int) -> Frame:
    """Sub-env 0's frame: poses from the simulator (every humanoid), sensing from ``td``."""
    return Frame(step, sim.robot_pose[0].copy(), sim.humans.pos[0].copy(),
                 bool((td["hit_id"][0] == HIT_HUMANOID).any()), int(td["behaviour"][0]),
                 td["depth"][0, 0].numpy().copy())


@torch.no_grad()
def record_policy_episode(env, policy, episode_id: int, every: int = 5):
    """Run episode ``episode_id`` in sub-env 0 of a (transformed) TorchRL env with a TorchRL
    policy, scripted or trained, acting deterministically. Returns the episode's scene and
    its frames (every ``every``-th step and the last)."""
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
            if out["next", "done"][0].item():
                frames.append(_frame(base.sim, out["next"], step))
                return scene, frames
            td = env.maybe_reset(step_mdp(out))


def draw_frame(ax, scene, frame: Frame, trail: np.ndarray, hfov_deg: float, max_depth: float):
    ax.clear()
    for i, (x0, y0, x1, y1, _) in enumerate(scene.boxes):
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, color="0.15" if i < scene.n_walls else "saddlebrown"))
    x, y, yaw = frame.robot_pose
    fov = Wedge((x, y), min(max_depth, 3.0), math.degrees(yaw) - hfov_deg / 2, math.degrees(yaw) + hfov_deg / 2,
                color="gold" if frame.target_visible else "lightgray", alpha=0.5)
    ax.add_patch(fov)
    ax.add_patch(Circle((x, y), ROBOT_RADIUS, color="tab:blue"))
    ax.plot([x, x + 0.5 * math.cos(yaw)], [y, y + 0.5 * math.sin(yaw)], color="white", lw=2)
    if len(trail) > 1:
        ax.plot(trail[:, 0], trail[:, 1], color="tab:red", lw=1, alpha=0.6)
    for k, (hx, hy) in enumerate(frame.humans):
        ax.add_patch(Circle((hx, hy), HUMAN_RADIUS, color="tab:red" if k == 0 else "tab:pink"))
    ax.set_xlim(-0.5, scene.size[0] + 0.5)
    ax.set_ylim(-0.5, scene.size[1] + 0.5)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    seen = "target in view" if frame.target_visible else "target not in view"
    ax.set_title(f"step {frame.step}   {BEHAVIOURS[frame.behaviour]}   {seen}")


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
    fig, axes = plt.subplots(1, len(chosen), figsize=(3 * len(chosen), height), dpi=80, squeeze=False)
    for ax, i in zip(axes[0], chosen):
        draw_frame(ax, scene, frames[i], trail[: i + 1], hfov_deg, max_depth)
        ax.title.set_fontsize(8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def write_video(scene, frames: list[Frame], path, hfov_deg: float = 90.0, max_depth: float = 10.0,
                fps: int = 10) -> Path:
    """Write ``frames`` as a GIF (or any format imageio infers from ``path``): the top-down
    view, and beside it the egocentric depth when the frames carry it (grey: near is dark;
    scaled to the episode's largest reading, metres or the normalised [0, 1])."""
    path = Path(path)
    with_depth = all(f.depth is not None for f in frames)
    height = 6 * scene.size[1] / scene.size[0] + 0.6
    fig, axes = plt.subplots(1, 2 if with_depth else 1, figsize=(10 if with_depth else 6, height), dpi=60,
                             squeeze=False, gridspec_kw={"width_ratios": [3, 2]} if with_depth else None)
    trail = np.array([f.humans[0] for f in frames])
    top = max((float(f.depth.max()) for f in frames), default=1.0) if with_depth else 1.0
    images = []
    for i, frame in enumerate(frames):
        draw_frame(axes[0, 0], scene, frame, trail[: i + 1], hfov_deg, max_depth)
        if with_depth:
            axes[0, 1].clear()
            axes[0, 1].imshow(frame.depth, cmap="gray", vmin=0.0, vmax=max(top, 1e-6))
            axes[0, 1].set_title("egocentric depth")
            axes[0, 1].set_xticks([])
            axes[0, 1].set_yticks([])
        fig.canvas.draw()
        images.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
    plt.close(fig)
    imageio.mimsave(path, images, duration=1000 / fps, loop=0)
    return path
