"""Training curves of a run directory, drawn from its CSV logs.

    python -m sda.eval.plots RUN_DIR [--out RUN_DIR/curves.png] [--smooth 20]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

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
    fig, axes = plt.subplots(3, 3, figsize=(13, 9))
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
    plt.close(fig)
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--smooth", type=int, default=20)
    args = parser.parse_args()
    print(plot_run(args.run_dir, args.out or args.run_dir / "curves.png", args.smooth))


if __name__ == "__main__":
    main()
