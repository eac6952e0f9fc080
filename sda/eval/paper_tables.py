"""The paper's ablation tables on the study's task: one generated Markdown file per table
under ``results/tables/``, our numbers beside the paper's, and for every row a paired test
against the table's reference row over the same test episodes.

    python -m sda.eval.paper_tables status      # each row: its run's frames, its evaluation
    python -m sda.eval.paper_tables evaluate    # evaluate every finished run not yet evaluated
    python -m sda.eval.paper_tables write       # regenerate every table from the evaluations

Every row is seed 0 of a stage-1 run on ``env=search`` with the trajectory in the robot's
frame, evaluated on the study's 100 test episodes with deterministic actions, at the
table's budget. A reference row that is one of the study's runs is its committed budget
evaluation (``results/study/budget/``), so no run is trained twice. ``write`` reads only
committed evaluations, so it regenerates the committed tables byte for byte; a row whose
evaluation does not exist yet is listed as not run.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path

from sda.checkpoint import finalize, newest_frames
from sda.eval.paired import paired_rows, read_episodes
from sda.models.loading import trained_sensors

EPISODES = 100  # the study's test episodes 0..99
METRICS = ("S", "SPS", "F", "CR", "ES")  # the paper's columns; CR: lower is better
ALPHA = 0.05


@dataclass(frozen=True)
class Row:
    label: str
    evaluation: str  # its evaluation directory, relative to the checkout
    paper: dict  # the paper's stage-1 numbers (metric -> value)
    run: str = ""  # the run directory to evaluate; "" for an evaluation the study made


@dataclass(frozen=True)
class Table:
    title: str
    budget: int  # frames every row was trained for
    reference: str  # the label of the row every other row is tested against
    rows: tuple[Row, ...]
    paper_source: str
    notes: tuple[str, ...] = field(default_factory=tuple)


def trained_row(label: str, exp: str, budget: int, paper: dict) -> Row:
    name = f"{exp}_seed0"
    return Row(label, f"results/tables/eval/{name}_{budget}", paper, run=f"results/tables/runs/{name}")


BUDGET = 1_024_000
TRAJ20 = Row("20 (MLP)", "results/study/budget/traj20_robot_seed0_1024000_stage1",
             {"S": 0.92, "SPS": 0.46, "F": 0.44, "CR": 0.61, "ES": 0.50})
TABLES = {
    "traj_length": Table(
        "Trajectory length N (stage 1)", BUDGET, TRAJ20.label,
        (trained_row("1", "traj1_robot", BUDGET, {"S": 0.55, "SPS": 0.14, "F": 0.03, "CR": 0.75, "ES": 0.03}),
         trained_row("5", "traj5_robot", BUDGET, {"S": 0.62, "SPS": 0.25, "F": 0.05, "CR": 0.64, "ES": 0.06}),
         TRAJ20,
         trained_row("50", "traj50_robot", BUDGET, {"S": 0.70, "SPS": 0.29, "F": 0.08, "CR": 0.78, "ES": 0.08})),
        "the paper's appendix table 'Ablation on the length of trajectories' (250M frames, Habitat 3.0)"),
    "traj_encoder": Table(
        "Trajectory encoder (stage 1, N = 20)", BUDGET, TRAJ20.label,
        (TRAJ20,
         trained_row("Transformer", "traj20_robot_transformer", BUDGET,
                     {"S": 0.85, "SPS": 0.15, "F": 0.27, "CR": 0.76, "ES": 0.12})),
        "the paper's appendix table 'Ablation on the type of encoder' (250M frames, Habitat 3.0)"),
}


def root() -> Path:
    return Path(__file__).resolve().parents[2]


def evaluated(row: Row, base: Path) -> bool:
    return (base / row.evaluation / "episodes.csv").is_file()


def row_status(row: Row, table: Table, base: Path) -> str:
    if evaluated(row, base):
        return "evaluated"
    if not row.run:
        return "missing (an evaluation of the study's)"
    frames = newest_frames(base / row.run)
    return f"training, {frames:,} of {table.budget:,} frames" if frames < table.budget else "trained, not evaluated"


def evaluate_row(row: Row, base: Path, python: str = sys.executable):
    """Finalize a finished run (weights only) and evaluate it on the study's test episodes."""
    run = base / row.run
    finalize(run)
    subprocess.run([python, "-m", "sda.eval", "agent=stage1", f"checkpoints=[{run}]", "+env=search",
                    "env.split=test", f"episodes={EPISODES}", "num_envs=10", "progress=false",
                    f"hydra.run.dir={base / row.evaluation}", *trained_sensors(run)], cwd=base, check=True)


def cell(ours: float, paper: float) -> str:
    return f"{ours:.2f} ({paper:.2f})"


def verdict(paper_diff: float, ours_diff: float, p: float) -> str:
    """Whether our difference to the reference goes the paper's way, and whether it is significant."""
    if p >= ALPHA:
        return "not significant"
    return "the paper's direction" if (ours_diff > 0) == (paper_diff > 0) else "against the paper's direction"


def render(table: Table, base: Path) -> str:
    reference = next(r for r in table.rows if r.label == table.reference)
    lines = [f"### {table.title}", "",
             f"Seed 0 of each row, {table.budget:,} frames, `env=search`, trajectory in the robot's frame; "
             f"{EPISODES} test episodes, deterministic actions. Each cell: ours (the paper's, from "
             f"{table.paper_source}). Regenerate: `python -m sda.eval.paper_tables write`.", "",
             "| row | " + " | ".join(METRICS) + " |", "|---|" + "---|" * len(METRICS)]
    ref_episodes = read_episodes(base / reference.evaluation) if evaluated(reference, base) else None
    tests = []
    for row in table.rows:
        if not evaluated(row, base):
            lines.append(f"| {row.label} | " + " | ".join(f"– ({row.paper[m]:.2f})" for m in METRICS) + " |")
            tests.append(f"| {row.label} | not run yet |" + " |" * (len(METRICS) - 1))
            continue
        episodes = read_episodes(base / row.evaluation)
        means = {m: sum(e[m] for e in episodes.values()) / len(episodes) for m in METRICS}
        lines.append(f"| {row.label} | " + " | ".join(cell(means[m], row.paper[m]) for m in METRICS) + " |")
        if row is reference or ref_episodes is None:
            continue
        paired = {r["metric"]: r for r in paired_rows(episodes, ref_episodes)}
        tests.append(f"| {row.label} | " + " | ".join(
            f"{paired[m]['diff']:+.2f} (paper {row.paper[m] - reference.paper[m]:+.2f}), p {paired[m]['p']:.2g}: "
            f"{verdict(row.paper[m] - reference.paper[m], paired[m]['diff'], paired[m]['p'])}" for m in METRICS) + " |")
    lines += ["", f"Paired t-tests against {reference.label} over the same episodes (difference, the paper's "
              "difference, p; CR is better when lower):", "",
              "| row | " + " | ".join(METRICS) + " |", "|---|" + "---|" * len(METRICS), *tests]
    return "\n".join([*lines, *table.notes, ""])


def write(base: Path, out: Path | None = None) -> list[Path]:
    out = out or base / "results" / "tables"
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, table in TABLES.items():
        path = out / f"{name}.md"
        path.write_text(render(table, base))
        written.append(path)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m sda.eval.paper_tables", description=__doc__.split("\n\n")[0])
    parser.add_argument("command", choices=("status", "evaluate", "write"))
    parser.add_argument("--tables", default=",".join(TABLES), help=f"comma-separated, of {list(TABLES)}")
    args = parser.parse_args(argv)
    base = root()
    names = args.tables.split(",")
    unknown = sorted(set(names) - set(TABLES))
    if unknown:
        parser.error(f"unknown tables {unknown}; choose from {list(TABLES)}")
    if args.command == "write":
        for path in write(base):
            print(path)
        return
    for name in names:
        table = TABLES[name]
        for row in table.rows:
            status = row_status(row, table, base)
            if args.command == "evaluate" and status == "trained, not evaluated":
                evaluate_row(row, base)
                status = row_status(row, table, base)
            print(f"{name:14s} {row.label:14s} {status}")


if __name__ == "__main__":
    main()
