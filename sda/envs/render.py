"""Top-down pictures of an episode, drawn without GL and without pyplot (a matplotlib
``Figure`` on the Agg canvas, so no global backend is touched): the scene's walls and
furniture, the robot with its field of view (gold while the target is in view), the
humanoids and the target's trail, and beside them the egocentric depth image. Used by the
gymnasium env's ``render()`` and by the evaluation's videos and frame strips.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Rectangle, Wedge

from sda.sim.metrics import BEHAVIOURS
from sda.sim.raycast import HIT_HUMANOID
from sda.sim.world import HUMAN_RADIUS, ROBOT_RADIUS


@dataclass
class Frame:
    step: int
    robot_pose: np.ndarray
    humans: np.ndarray
    target_visible: bool
    behaviour: int
    depth: np.ndarray | None = None  # the first camera's depth image as the policy saw it


def sim_frame(sim, step: int, hit_id, behaviour, depth) -> Frame:
    """Sub-env 0's frame: poses from the simulator (every humanoid), sensing from what the
    policy saw (``hit_id``, ``behaviour`` and ``depth`` of sub-env 0, numpy or torch)."""
    return Frame(step, sim.robot_pose[0].copy(), sim.humans.pos[0].copy(), bool((hit_id == HIT_HUMANOID).any()),
                 int(behaviour), depth)


def draw_frame(ax, scene, frame: Frame, trail: np.ndarray, hfov_deg: float, max_depth: float, view=None):
    """One top-down frame on ``ax``; ``view`` (width, depth in metres, default the scene's
    size) is the floor area shown, the scene in its lower left corner."""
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
    width, depth = view or scene.size
    ax.set_xlim(-0.5, width + 0.5)
    ax.set_ylim(-0.5, depth + 0.5)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    seen = "target in view" if frame.target_visible else "target not in view"
    ax.set_title(f"step {frame.step}   {BEHAVIOURS[frame.behaviour]}   {seen}")


class FramePainter:
    """Paints frames of one scene as RGB arrays (H, W, 3, uint8): the top-down view, and
    the depth beside it when ``with_depth`` (grey, near is dark, scaled to ``depth_top``).
    The frame's pixel size follows from ``view`` (the floor area shown, width and depth in
    metres; default the scene's own size): painters given one view paint frames of one
    size whatever their scene, as a video of several episodes needs."""

    def __init__(self, scene, with_depth: bool, hfov_deg: float = 90.0, max_depth: float = 10.0,
                 depth_top: float | None = None, dpi: int = 60, view: tuple[float, float] | None = None):
        self.scene, self.hfov_deg, self.max_depth = scene, hfov_deg, max_depth
        self.view = tuple(view) if view is not None else tuple(scene.size)
        self.depth_top = max(depth_top if depth_top is not None else max_depth, 1e-6)
        height = 6 * self.view[1] / self.view[0] + 0.6
        self.figure = Figure(figsize=(10 if with_depth else 6, height), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.figure)
        self.axes = self.figure.subplots(1, 2 if with_depth else 1, squeeze=False,
                                         gridspec_kw={"width_ratios": [3, 2]} if with_depth else None)[0]

    def paint(self, frame: Frame, trail: np.ndarray) -> np.ndarray:
        draw_frame(self.axes[0], self.scene, frame, trail, self.hfov_deg, self.max_depth, self.view)
        if len(self.axes) > 1:
            self.axes[1].clear()
            self.axes[1].imshow(frame.depth, cmap="gray", vmin=0.0, vmax=self.depth_top)
            self.axes[1].set_title("egocentric depth")
            self.axes[1].set_xticks([])
            self.axes[1].set_yticks([])
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()
