"""Training curves drawn from the runs' CSV logs.

    python -m sda.eval.plots RUN_DIR [--out RUN_DIR/curves.png] [--smooth 20]
    python -m sda.eval.plots RUN_A RUN_B ... --compare --out compare.png

``--compare`` draws several runs in one figure, the way the paper's stage-2 figure
compares them: the first-encounter step and the following distance (FD, mean distance
after the first encounter) over training; ``--panels`` names other logged curves, e.g.
the held-out evaluations every run makes at each ``eval_every``:

    python -m sda.eval.plots RUN_A RUN_B --compare --panels heldout/S,heldout/F,heldout/ES
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # drawn without pyplot: no global backend is touched

PANELS = ("episode/S", "episode/F", "episode/SPS", "episode/CR", "episode/ES", "episode/return",
          "episode/first_encounter_step", "train/explained_variance", "time/frames_per_s")


def read_curve(run_dir: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    path = Path(run_dir) / "csv" / "scalars" / f"{name}.csv"
    if not path.is_file():
        return np.zeros(0), np.zeros(0)
    rows = np.loadtxt(path, delimiter=",", ndmin=2)
    return rows[:, 0], rows[:, 1]


def smooth(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing moving average (per-batch episode stats are noisy: few episodes end per batch)."""
    if window <= 1 or len(values) < window:
        return values
    csum = np.cumsum(np.insert(values, 0, 0.0))
    out = (csum[window:] - csum[:-window]) / window
    return np.concatenate([np.cumsum(values[:window - 1]) / np.arange(1, window), out])


def plot_run(run_dir: Path, out: Path, window: int = 20) -> Path:
    fig = Figure(figsize=(13, 9))
    axes = fig.subplots(3, 3)
    for ax, name in zip(axes.flat, PANELS):
        x, y = read_curve(run_dir, name)
        if len(x):
            ax.plot(x, y, color="0.8", lw=0.8)
            ax.plot(x, smooth(y, window), color="C0", lw=1.6)
        ax.set_title(name)
        ax.set_xlabel("frames")
    fig.suptitle(str(run_dir))
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    return out


COMPARE_PANELS = (("episode/first_encounter_step", "first-encounter step"),
                  ("episode/FD", "following distance after the first encounter (m)"))


def compare_runs(run_dirs: list[Path], out: Path, window: int = 20, panels=COMPARE_PANELS) -> Path:
    """``compare_figure`` saved to ``out``."""
    compare_figure(run_dirs, window, panels).savefig(out, dpi=80)
    return out


def compare_figure(run_dirs: list[Path], window: int = 20, panels=COMPARE_PANELS) -> Figure:
    """Curves of several runs side by side, one line per run, one panel per (logged name,
    title) of ``panels`` (default: first-encounter step and following distance). A curve
    with fewer points than ``window`` (a held-out one) is drawn unsmoothed, with markers."""
    fig = Figure(figsize=(6 * len(panels), 4))
    axes = np.atleast_1d(fig.subplots(1, len(panels)))
    for ax, (name, title) in zip(axes, panels):
        for run in run_dirs:
            x, y = read_curve(run, name)
            if len(x):
                ax.plot(x, smooth(y, window), lw=1.6, label=Path(run).name, marker="o" if len(x) < window else None,
                        ms=3)
        ax.set_title(title)
        ax.set_xlabel("frames")
        if ax.lines:
            ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", type=Path, nargs="+")
    parser.add_argument("--compare", action="store_true", help="several runs in one figure")
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--smooth", type=int, default=20)
    parser.add_argument("--panels", help="with --compare: the logged curves to draw, comma-separated "
                        "(e.g. heldout/S,heldout/F; default: the first-encounter step and FD)")
    args = parser.parse_args(argv)
    if args.compare:
        panels = [(name, name) for name in args.panels.split(",")] if args.panels else COMPARE_PANELS
        print(compare_runs(args.run_dirs, args.out or Path("compare.png"), args.smooth, panels))
        return
    if args.panels:
        parser.error("--panels goes with --compare")
    if len(args.run_dirs) != 1:
        parser.error("give one run directory, or several with --compare")
    print(plot_run(args.run_dirs[0], args.out or args.run_dirs[0] / "curves.png", args.smooth))


if __name__ == "__main__":
    main()
