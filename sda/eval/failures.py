"""Failure causes of evaluated episodes: a table of shares and a bar chart.

    python -m sda.eval.failures EVAL_DIR [EVAL_DIR ...]

Reads the ``failure_cause`` column that every evaluation writes (rules in
``sda/sim/failures.py``) and prints, per evaluation, each cause's share of the failed
episodes beside the paper's shares over its 100 failed episodes; writes
``failures.png`` into the first directory.
"""

from __future__ import annotations

import argparse
from collections import Counter
from pathlib import Path

from matplotlib.figure import Figure  # drawn without pyplot: no global backend is touched

from sda.eval.runner import read_episode_rows
from sda.sim.failures import FAILURE_CAUSES

CAUSES = [c for c in FAILURE_CAUSES if c != "none"]
PAPER_SHARES = {"constrained_movement": 0.28, "blind_spot": 0.25, "not_found": 0.22, "moving_backwards": 0.22,
                "walking_into_humanoid": 0.03}


def shares(folder) -> tuple[dict, int]:
    """Each cause's share of the failed episodes of one evaluation, and how many failed."""
    path = Path(folder) / "episodes.csv"
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist: run evaluate.py into {folder} first")
    rows = read_episode_rows(folder)
    if rows and "failure_cause" not in rows[0]:
        raise ValueError(f"{path} has no failure_cause column (an evaluation from before it existed): re-run it")
    counts = Counter(r["failure_cause"] for r in rows if r["failure_cause"] != "none")
    failed = sum(counts.values())
    return {c: counts.get(c, 0) / failed if failed else 0.0 for c in CAUSES}, failed


def table(evaluations: dict[str, tuple[dict, int]]) -> str:
    names = list(evaluations)
    lines = ["| cause | " + " | ".join(f"{n} ({evaluations[n][1]} failed)" for n in names) + " | paper (100 failed) |",
             "|---|" + "---|" * (len(names) + 1)]
    for cause in CAUSES:
        paper = PAPER_SHARES.get(cause)
        cells = [f"{evaluations[n][0][cause]:.0%}" for n in names] + [f"{paper:.0%}" if paper is not None else "-"]
        lines.append(f"| {cause} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def bar_chart(evaluations: dict[str, tuple[dict, int]], path: Path) -> Path:
    fig = Figure(figsize=(8, 3.5), dpi=100)
    ax = fig.subplots()
    series = {**{n: s for n, (s, _) in evaluations.items()}, "paper": {c: PAPER_SHARES.get(c, 0.0) for c in CAUSES}}
    width = 0.8 / len(series)
    for i, (name, values) in enumerate(series.items()):
        ax.bar([k + i * width for k in range(len(CAUSES))], [values[c] for c in CAUSES], width, label=name)
    ax.set_xticks([k + 0.4 - width / 2 for k in range(len(CAUSES))], [c.replace("_", "\n") for c in CAUSES],
                  fontsize=7)
    ax.set_ylabel("share of failed episodes")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    return Path(path)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("evaluations", nargs="+", help="evaluate.py output directories")
    args = parser.parse_args(argv)
    evaluations = {Path(f).name: shares(f) for f in args.evaluations}
    print(table(evaluations))
    print(f"chart: {bar_chart(evaluations, Path(args.evaluations[0]) / 'failures.png')}")


if __name__ == "__main__":
    main()
