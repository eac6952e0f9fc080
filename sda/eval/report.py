"""The report command: evaluation outputs -> the paper's table layout.

    python -m sda.eval.report "Baseline=outputs/eval_baseline" "SDA S2=outputs/eval_s2" \\
        --reference Baseline [--format latex] [--paper table1] [--compute] [--p-values] [--iqm]

Each ``NAME=DIR`` is one row: an ``evaluate.py`` output directory (its ``summary.json``
holds one mean per training seed). A cell is the mean ± std over training seeds; a ``*``
marks a significant difference from the reference row (Welch's t-test, p < 0.05;
``--p-values`` prints the p-values themselves, in Markdown). With
``--paper table1`` the paper's published row of the same name is printed under ours;
``--compute`` adds each agent's parameter count, its single-step CPU latency at batch 1
(median and p95, threads stated) and the training compute behind its checkpoints
(frames, wall time, machine, from the run's logs). ``--iqm`` adds the interquartile mean
of each row and metric over its seeds' episodes with 95 % stratified-bootstrap intervals
over seeds (rliable), the robust aggregate beside Welch's test on the means.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from sda.eval.runner import read_episode_rows, read_summary
from sda.eval.tables import TABLE_METRICS, comparison_table, iqm_table, p_value_table
from sda.sim.metrics import PAPER_METRICS

# The paper's Table 1 (ICLR 2025), mean over training seeds as published (ES of the
# Heuristic Expert not given). Rows: the names this report matches against.
PAPER_TABLES = {
    "table1": {
        "Heuristic Expert": {"S": 1.00, "SPS": 0.97, "F": 0.51, "CR": 0.52},
        "Baseline (GT hGPS)": {"S": 0.97, "SPS": 0.65, "F": 0.44, "CR": 0.51, "ES": 0.55},
        "Baseline+Proximity (GT hGPS)": {"S": 0.97, "SPS": 0.64, "F": 0.57, "CR": 0.58, "ES": 0.63},
        "SDA S1 (GT traj)": {"S": 0.92, "SPS": 0.46, "F": 0.44, "CR": 0.61, "ES": 0.50},
        "Baseline": {"S": 0.76, "SPS": 0.34, "F": 0.29, "CR": 0.48, "ES": 0.40},
        "Baseline+Proximity": {"S": 0.85, "SPS": 0.41, "F": 0.37, "CR": 0.58, "ES": 0.41},
        "SDA S2": {"S": 0.91, "SPS": 0.45, "F": 0.39, "CR": 0.57, "ES": 0.43},
    },
}


def parse_row(spec: str) -> tuple[str, Path]:
    if "=" not in spec:
        raise ValueError(f"row {spec!r}: give NAME=EVAL_DIR (an evaluate.py output directory)")
    name, folder = spec.split("=", 1)
    if not name.strip():
        raise ValueError(f"row {spec!r} has no name: give NAME=EVAL_DIR")
    summary = Path(folder) / "summary.json"
    if not summary.is_file():
        raise FileNotFoundError(f"row {name!r}: {summary} does not exist (run evaluate.py into {folder} first)")
    return name, Path(folder)


def seed_means(folder: Path) -> dict[str, dict]:
    """Each training seed's (run's) metric means in an evaluation, by run directory."""
    return read_summary(folder)["per_run"]


def check_comparable(rows: dict[str, Path]) -> None:
    """Refuse to table and test rows evaluated on different splits or episode counts:
    their means are of different episodes, so a test between them means nothing. (Rows
    with different evaluation noise are comparable: the paper's Table 6 compares them.)"""
    played = {name: (s["split"], s["episodes"]) for name, s in ((n, read_summary(f)) for n, f in rows.items())}
    if len(set(played.values())) > 1:
        raise ValueError("rows were evaluated on different episodes, so they cannot be compared: "
                         + "; ".join(f"{name}: split {split}, {n} episodes" for name, (split, n) in played.items())
                         + ". Evaluate every row on the same split and episode count")


def parse_rows(specs) -> dict[str, Path]:
    """``NAME=DIR`` specs as a dict, refusing a name given twice."""
    rows: dict[str, Path] = {}
    for spec in specs:
        name, folder = parse_row(spec)
        if name in rows:
            raise ValueError(f"row name {name!r} is given twice ({rows[name]} and {folder}): name each row once")
        rows[name] = folder
    return rows


def seed_summaries(folder: Path) -> list[dict]:
    """One dict of metric means per training seed (run) of an evaluation."""
    return list(seed_means(folder).values())


def episode_scores(folder: Path, metrics=PAPER_METRICS) -> dict[str, np.ndarray]:
    """metric -> a (training seeds, episodes) matrix of an evaluation's per-episode values,
    seeds in the order the evaluation lists them, episodes by id."""
    rows = read_episode_rows(folder)
    runs = list(dict.fromkeys(r["run"] for r in rows))
    by_run = {run: sorted((r for r in rows if r["run"] == run), key=lambda r: r["episode_id"]) for run in runs}
    return {k: np.array([[r[k] for r in by_run[run]] for run in runs], dtype=np.float64) for k in metrics}


def paper_rows(table: str, names) -> dict[str, list[dict]]:
    """The paper's published values for the rows of ours that share a name."""
    published = PAPER_TABLES[table]
    nan = float("nan")
    return {f"{name} (paper)": [{k: published[name].get(k, nan) for k in TABLE_METRICS}]
            for name in names if name in published}


def report(rows: dict[str, Path], reference: str, fmt: str = "markdown", paper: str | None = None,
           compute: bool = False, p_values: bool = False, iqm: bool = False) -> str:
    check_comparable(rows)
    methods = {name: seed_summaries(folder) for name, folder in rows.items()}
    out = [comparison_table(methods, reference, fmt=fmt)]
    if p_values:
        out.append("\n" + p_value_table(methods, reference))
    if iqm:
        out.append("\n" + iqm_table({name: episode_scores(folder) for name, folder in rows.items()}, PAPER_METRICS))
    if paper:
        published = paper_rows(paper, rows)
        if published:
            ours = f"{reference} (ours)"  # the reference row again, named apart from the paper's rows
            out.append(f"\nThe paper's {paper} (published means) beside our {reference}:\n")
            out.append(comparison_table({ours: methods[reference]} | published, ours, fmt=fmt,
                                        seed_counts=False).split("\n(mean")[0])
    if compute:
        from sda.eval.compute import compute_table  # loads agents and times them: only when asked
        out.append("\n" + compute_table(rows, fmt))
    return "\n".join(out)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rows", nargs="+", help="NAME=EVAL_DIR, one per table row")
    parser.add_argument("--reference", required=True, help="the NAME every other row is tested against")
    parser.add_argument("--format", default="markdown", choices=("markdown", "latex"))
    parser.add_argument("--paper", choices=sorted(PAPER_TABLES), help="print the paper's published rows too")
    parser.add_argument("--compute", action="store_true", help="parameters, latency and training compute")
    parser.add_argument("--p-values", action="store_true", help="Welch's p-value of every row and metric (Markdown)")
    parser.add_argument("--iqm", action="store_true",
                        help="interquartile means with 95%% stratified-bootstrap intervals over seeds (Markdown)")
    args = parser.parse_args(argv)
    try:
        rows = parse_rows(args.rows)
        if args.reference not in rows:
            parser.error(f"--reference {args.reference!r} is not one of the rows {sorted(rows)}")
        print(report(rows, args.reference, args.format, args.paper, args.compute, args.p_values, args.iqm))
    except (ValueError, FileNotFoundError) as err:
        parser.exit(2, f"{parser.prog}: error: {err}\n")


if __name__ == "__main__":
    main()
