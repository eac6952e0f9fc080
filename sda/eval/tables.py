"""Markdown tables of episode metrics (mean and standard deviation over episodes)."""

from __future__ import annotations

import numpy as np

TABLE_METRICS = ("S", "SPS", "F", "CR", "BYR", "TD", "FD", "ES")


def metrics_table(runs: dict[str, list[dict]]) -> str:
    """One row per run; each cell ``mean ± std`` over the run's episodes (NaNs skipped)."""
    lines = ["| run | " + " | ".join(TABLE_METRICS) + " |",
             "|---|" + "---|" * len(TABLE_METRICS)]
    for name, rows in runs.items():
        cells = []
        for k in TABLE_METRICS:
            v = np.array([r[k] for r in rows], dtype=np.float64)
            v = v[~np.isnan(v)]
            cells.append(f"{v.mean():.2f} ± {v.std():.2f}" if len(v) else "n/a")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)
