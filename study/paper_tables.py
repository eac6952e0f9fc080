"""The paper's ablation tables on the study's task: one generated Markdown file per table
under ``results/tables/``, our numbers beside the paper's, and for every row a paired test
against the table's reference row over the same test episodes.

    python -m study.paper_tables status      # each row: its run's frames, its evaluation
    python -m study.paper_tables evaluate    # evaluate every finished run not yet evaluated
    python -m study.paper_tables write       # regenerate every table from the evaluations

Every row is seed 0 of a run on ``env=search`` (stage-1 rows with the trajectory in the
robot's frame), evaluated on the study's 100 test episodes with deterministic actions, at
the table's budget. A row that is one of the study's runs reuses its committed evaluation
(``results/study/``), so no run is trained or evaluated twice; the evaluation-only tables
(latent rate, humanoid speed, humanoids) evaluate the study's runs with other settings. ``write`` reads only
committed evaluations, so it regenerates the committed tables byte for byte; a row whose
evaluation does not exist yet is listed as not run.
"""

from __future__ import annotations

import argparse
import json
import re
from dataclasses import dataclass, field, replace
from datetime import datetime
from pathlib import Path

from sda.checkpoint import PREFIX, finalize, load_checkpoint, newest_frames, resolve_checkpoint
from sda.eval.compute import training_seconds
from sda.eval.paired import paired_rows, read_episodes
from sda.eval.runner import STUDY_PROTOCOL, evaluate_with
from sda.models.loading import trained_sensors
from sda.sim.metrics import PAPER_METRICS

EPISODES = 100  # the study's test episodes 0..99
ALPHA = 0.05


@dataclass(frozen=True)
class Row:
    label: str
    evaluation: str  # its evaluation directory, relative to the checkout
    paper: dict | None  # the paper's numbers (metric -> value); None: the paper has no such row
    run: str = ""  # the run directory to evaluate; "" for an evaluation the study made
    agent: str = "stage1"  # evaluate.py's agent
    overrides: tuple[str, ...] = ()  # evaluate.py overrides: what this row changes at evaluation
    eval_run: str | None = None  # the run to read from an evaluation of several (the study's)
    versus: str = ""  # the label of the row it is tested against ("": the table's reference)
    frames: int = 0  # the frames its own run trains (0: the table's budget; a fine-tuning's are fewer)
    snapshot: int = 0  # evaluate the run's weights-only snapshot at these frames (0: its newest checkpoint)

    @property
    def checkpoint(self) -> str:
        """What ``evaluate.py`` loads: the run directory, or one of its snapshots."""
        return f"{self.run}/checkpoints/snapshots/{PREFIX}{self.snapshot:012d}.pt" if self.snapshot else self.run


@dataclass(frozen=True)
class Table:
    title: str
    budget: int  # frames every row was trained for (0: each row's label says)
    reference: str  # the label of the row every other row is tested against
    rows: tuple[Row, ...]
    paper_source: str
    notes: tuple[str, ...] = field(default_factory=tuple)
    setup: str = (f"`env=search`, SDA's trajectory in the robot's frame; {EPISODES} test episodes, "
                  "deterministic actions")  # the task, trajectory frame and episodes every row shares


TABLE_RUNS = "results/tables/runs/"  # the runs trained for the tables; the study's are under results/study/


def trained_row(label: str, exp: str, budget: int, paper: dict | None, **settings) -> Row:
    """A row trained for a table: seed 0 of ``results/tables/runs/EXP_seed0``."""
    name = f"{exp}_seed0"
    return Row(label, f"results/tables/eval/{name}_{budget}", paper, run=TABLE_RUNS + name, **settings)


def study_row(label: str, folder: str, run: str, paper: dict) -> Row:
    """A row the study already evaluated: seed 0's episodes of its committed evaluation."""
    return Row(label, f"results/study/{folder}", paper, eval_run=f"results/study/{run}")


def evaluated_row(label: str, run: str, agent: str, overrides: tuple[str, ...], paper: dict | None,
                  **settings) -> Row:
    """A study run evaluated with other settings (evaluation only)."""
    name = run + "".join(f"_{o.split('=')[0].split('.')[-1]}{o.split('=')[1]}" for o in overrides)
    return Row(label, f"results/tables/eval/{name}", paper, run=f"results/study/{run}", agent=agent,
               overrides=overrides, **settings)


def paper(s, sps, f, cr, es) -> dict:
    return dict(zip(PAPER_METRICS, (s, sps, f, cr, es)))


BUDGET = 1_024_000
TRAJ20 = Row("20 (MLP)", "results/study/budget/traj20_robot_seed0_1024000_stage1", paper(0.92, 0.46, 0.44, 0.61, 0.50))
STAGE2 = ", stage 2"  # a stage-2 row's label: its stage-1 row's and this (+sweep=table_stage2)
STAGE2_NOTE = ("Each stage-2 row (`+sweep=table_stage2`) is 1.024M frames of the study's stage-2 recipe that follows "
               "(the DAgger mix, the relative loss, the boxes in psi's history) on its row's own 1.024M-frame stage-1 "
               "run, tested against the N = 20 MLP row's stage 2, trained alike on `results/tables/runs/"
               "traj20_robot_seed0` (the study kept no weights at 1.024M).")


def stage2_row(label: str, exp: str, paper: dict | None = None, reference: str = "20 (MLP)") -> Row:
    """The stage 2 of a table's stage-1 row ``label``, trained on that row's run."""
    versus = "" if exp == "traj20_robot" else reference + STAGE2
    return trained_row(label + STAGE2, f"{exp}_stage2", BUDGET, paper, agent="stage2", versus=versus)


TRAJ20_STAGE2 = stage2_row("20 (MLP)", "traj20_robot")
SDA_S2 = "traj20_robot_stage2_seed0"
SDA_S2_PAPER = paper(0.91, 0.45, 0.39, 0.57, 0.43)  # the paper's SDA S2, one humanoid at constant speed
# The study's stage 2 that follows (the DAgger mix, the relative loss, boxes in psi's history):
# the evaluation-only tables test it beside the paper's recipe, which finds but does not follow here
BOXES_S2, BOXES = "traj20_robot_stage2_boxes_seed0", "SDA S2 (boxes recipe)"
BOXES_NOTE = (f"The {BOXES} rows are the study's `{BOXES_S2}` (the DAgger mix, the relative loss and the "
              "detector boxes in psi's history, 1.024M frames of stage 2), each tested against itself evaluated "
              "as it was trained; the paper's numbers beside them are its SDA S2's.")


def boxes_rows(reference: str, settings: tuple[tuple[str, tuple[str, ...], dict | None], ...]) -> tuple[Row, ...]:
    """The boxes recipe's stage 2 evaluated as it trained (``reference``) and with each
    (label, evaluate.py overrides, the paper's numbers) of ``settings``, each tested against it."""
    # tested against nothing: the paper has one SDA S2, so its numbers cannot tell two recipes apart
    first = replace(study_row(reference, "eval_sda_stage2_boxes", BOXES_S2, SDA_S2_PAPER), versus=reference)
    return (first, *(evaluated_row(label, BOXES_S2, "stage2", overrides, numbers, versus=reference)
                     for label, overrides, numbers in settings))
NOISE_FRAMES = 1_024_000  # fine-tuning per noise type (the paper: 1M)
# noise -> (the paper's Baseline, the paper's SDA); "all" is ours: the paper's nearest row is depth + box
NOISE_PAPER = {"depth": (paper(0.70, 0.32, 0.26, 0.43, 0.20), paper(0.83, 0.42, 0.34, 0.30, 0.37)),
               "bbox": (paper(0.73, 0.30, 0.24, 0.44, 0.15), paper(0.83, 0.41, 0.30, 0.28, 0.35)),
               "actuators": (paper(0.71, 0.29, 0.24, 0.42, 0.31), paper(0.81, 0.41, 0.35, 0.42, 0.40)),
               "all": (None, None)}
BASELINE_PAPER = paper(0.76, 0.34, 0.29, 0.48, 0.40)
ORCA = ("env.human_avoidance=orca", "env.waypoint_radius=0.2")  # env=orca's settings, on the study's task


def noise_rows(noise: str) -> tuple[Row, Row]:
    """The Baseline (stage 1) and SDA (its adapter) fine-tuned with one noise type, evaluated with it."""
    baseline, sda = NOISE_PAPER[noise]
    evaluation = (f"+noise={noise}",)
    return (trained_row(f"Baseline, {noise}", f"baseline_stage1_{noise}", 5_120_000, baseline,
                        overrides=evaluation, frames=NOISE_FRAMES),
            trained_row(f"SDA S2, {noise}", f"traj20_robot_stage2_{noise}", 5_120_000, sda, agent="stage2",
                        overrides=evaluation, versus=f"Baseline, {noise}", frames=NOISE_FRAMES))


STUDY_FRAMES = 5_120_000  # the study's budget; its runs kept a snapshot every SNAPSHOT frames
SNAPSHOT = 1_024_000
STUDY_STAGE2_FRAMES = 1_024_000  # the study's stage-2 runs (results/study/*_stage2_seed*), frozen stage 1 beside
BUDGET_RUNS = {"Baseline": "baseline", "SDA S1": "traj20_robot"}  # label -> the study's exp


def budget_rows(until: int = 2 * STUDY_FRAMES) -> tuple[Row, ...]:
    """The study's budget table extended: the Baseline and SDA S1 at every snapshot, the
    study's evaluations up to its budget, then the continuation's (``+sweep=table_budget``).
    SDA is tested against the Baseline at the same frames, the Baseline against itself at
    the study's budget (does it learn to follow later?), and SDA at the end against z = 0."""
    rows = []
    for frames in range(SNAPSHOT, until + 1, SNAPSHOT):
        for label, exp in BUDGET_RUNS.items():
            name = f"{label}, {frames / 1e6:.3f}M"
            versus = f"Baseline, {frames / 1e6:.3f}M" if label != "Baseline" else ""
            if frames <= STUDY_FRAMES:
                rows.append(Row(name, f"results/study/budget/{exp}_seed0_{frames}_stage1", None, versus=versus))
            else:
                rows.append(Row(name, f"results/tables/eval/{exp}_budget_seed0_{frames}", None,
                                run=f"{TABLE_RUNS}{exp}_budget_seed0", versus=versus, frames=until - STUDY_FRAMES,
                                snapshot=frames - STUDY_FRAMES))
    final = rows[-1]
    rows.append(replace(final, label=f"SDA S1 with z = 0, {until / 1e6:.3f}M", agent="stage1_zero_z",
                        evaluation=final.evaluation + "_zero_z", versus=final.label))
    return tuple(rows)


STUDY_SCENES = "SDA S1 (world frame), 1,000 apartments, test split"  # the study's traj20_seed0
SCENES = 20  # training apartments of the scene-repetition runs (+sweep=table_scenes)
IN_THEM = ("env.split=train", f"env.num_scenes={SCENES}")  # new episodes in those apartments


def scene_rows(where: str, overrides: tuple[str, ...]) -> tuple[Row, ...]:
    """The world-frame SDA S1 trained on SCENES apartments, with z and with z = 0, and the
    Baseline trained on the same apartments, evaluated ``where``."""
    sda = f"SDA S1 (world frame), {SCENES} apartments, {where}"
    suffix = "seen" if overrides else "test"
    rows = []  # on the test split, SDA is tested against the study's, trained on 1,000 apartments
    for label, exp, agent, versus in ((sda, "traj20", "stage1", "" if overrides else STUDY_SCENES),
                                      (f"z = 0, {SCENES} apartments, {where}", "traj20", "stage1_zero_z", sda),
                                      (f"Baseline, {SCENES} apartments, {where}", "baseline", "stage1", sda)):
        name = f"{exp}_scenes{SCENES}_seed0"
        zero = "_zero_z" if agent.endswith("zero_z") else ""
        rows.append(Row(label, f"results/tables/eval/{name}_{STUDY_FRAMES}_{suffix}{zero}", None, run=TABLE_RUNS + name,
                        agent=agent, overrides=overrides, versus=versus))
    return tuple(rows)


TABLES = {
    "traj_length": Table(
        "Trajectory length N (stage 1 and stage 2)", BUDGET, TRAJ20.label,
        (trained_row("1", "traj1_robot", BUDGET, paper(0.55, 0.14, 0.03, 0.75, 0.03)),
         trained_row("5", "traj5_robot", BUDGET, paper(0.62, 0.25, 0.05, 0.64, 0.06)),
         TRAJ20,
         trained_row("50", "traj50_robot", BUDGET, paper(0.70, 0.29, 0.08, 0.78, 0.08)),
         stage2_row("1", "traj1_robot"), stage2_row("5", "traj5_robot"), TRAJ20_STAGE2,
         stage2_row("50", "traj50_robot")),
        "the paper's appendix table 'Ablation on the length of trajectories' (250M frames, Habitat 3.0; "
        "stage 1 only)", ("", STAGE2_NOTE)),
    "traj_encoder": Table(
        "Trajectory encoder (N = 20, stage 1 and stage 2)", BUDGET, TRAJ20.label,
        (TRAJ20,
         trained_row("Transformer", "traj20_robot_transformer", BUDGET, paper(0.85, 0.15, 0.27, 0.76, 0.12)),
         TRAJ20_STAGE2, stage2_row("Transformer", "traj20_robot_transformer")),
        "the paper's appendix table 'Ablation on the type of encoder' (250M frames, Habitat 3.0; stage 1 only)",
        ("", STAGE2_NOTE)),
    "privileged": Table(
        "Privileged information (stage 1 and stage 2)", BUDGET, "traj (GT)",
        (trained_row("hGPS + traj (GT)", "hgps_traj_robot", BUDGET, paper(0.94, 0.58, 0.45, 0.64, 0.52)),
         trained_row("hGPS (GT)", "baseline_hgps", BUDGET, paper(0.93, 0.62, 0.46, 0.64, 0.48)),
         replace(TRAJ20, label="traj (GT)"),
         trained_row("z from hGPS (hGPS_A's stage 1)", "hgps_latent", BUDGET, None),
         trained_row("z from hGPS + traj (hGPS_A + traj_A's stage 1)", "hgps_traj_latent_robot", BUDGET, None),
         replace(TRAJ20_STAGE2, label="traj (GT)" + STAGE2, paper=SDA_S2_PAPER),
         stage2_row("hGPS_A", "hgps_latent", paper(0.70, 0.31, 0.05, 0.70, 0.03), "traj (GT)"),
         stage2_row("hGPS_A + traj_A", "hgps_traj_latent_robot", paper(0.57, 0.21, 0.05, 0.30, 0.02), "traj (GT)")),
        "the paper's Table 2 (250M frames, Habitat 3.0)",
        ("", "The z-from-hGPS rows are the stage-1 policies of the paper's stage-2 rows hGPS_A and hGPS_A + traj_A; "
         "the paper gives no stage-1 numbers for them.", "", STAGE2_NOTE)),
    "latent_rate": Table(
        "Latent update rate (SDA stage 2, evaluation only)", 5_120_000, "every step",
        (study_row("every step", "eval_sda_stage2", SDA_S2, SDA_S2_PAPER),
         evaluated_row("every 2 steps", SDA_S2, "stage2", ("hold_every=2",), paper(0.87, 0.39, 0.44, 0.63, 0.48)),
         evaluated_row("every 100 steps", SDA_S2, "stage2", ("hold_every=100",),
                       paper(0.85, 0.38, 0.43, 0.64, 0.46)),
         *boxes_rows(f"{BOXES}, every step",
                     ((f"{BOXES}, every 2 steps", ("hold_every=2",), paper(0.87, 0.39, 0.44, 0.63, 0.48)),
                      (f"{BOXES}, every 100 steps", ("hold_every=100",), paper(0.85, 0.38, 0.43, 0.64, 0.46))))),
        "the paper's table 'SDA performance considering missing readers' (Habitat 3.0)",
        ("", "The SDA stage-2 run is `traj20_robot_stage2_seed0` (1.024M frames of stage 2 on the 5.12M-frame "
         "stage-1 run); z_hat is refreshed every k steps (`hold_every`).", "", BOXES_NOTE)),
    "human_speed": Table(
        "Humanoid speed (SDA stage 2, evaluation only)", 5_120_000, "constant",
        (study_row("constant", "eval_sda_stage2", SDA_S2, SDA_S2_PAPER),
         evaluated_row("half", SDA_S2, "stage2", ("env.speed_mode=half",), paper(0.87, 0.57, 0.28, 0.13, 0.70)),
         evaluated_row("random", SDA_S2, "stage2", ("env.speed_mode=random",),
                       paper(0.90, 0.45, 0.25, 0.48, 0.40)),
         *boxes_rows(f"{BOXES}, constant",
                     ((f"{BOXES}, half", ("env.speed_mode=half",), paper(0.87, 0.57, 0.28, 0.13, 0.70)),
                      (f"{BOXES}, random", ("env.speed_mode=random",), paper(0.90, 0.45, 0.25, 0.48, 0.40))))),
        "the paper's appendix table on humanoid speed (Habitat 3.0)",
        ("", "Trained at constant speed, evaluated at each speed (`env.speed_mode`).", "", BOXES_NOTE)),
    "humans": Table(
        "1, 2 and 3 humanoids (evaluation only)", 5_120_000, "SDA S2, 1 humanoid",
        (study_row("SDA S2, 1 humanoid", "eval_sda_stage2", SDA_S2, SDA_S2_PAPER),
         study_row("Baseline, 1 humanoid", "eval_baseline", "baseline_seed0", BASELINE_PAPER),
         evaluated_row("SDA S2, 2 humanoids", SDA_S2, "stage2", ("env.n_humans=2",),
                       paper(0.80, 0.41, 0.18, 0.68, 0.20)),
         evaluated_row("Baseline, 2 humanoids", "baseline_seed0", "stage1", ("env.n_humans=2",),
                       paper(0.76, 0.36, 0.09, 0.80, 0.11), versus="Baseline, 1 humanoid"),
         evaluated_row("SDA S2, 3 humanoids", SDA_S2, "stage2", ("env.n_humans=3",),
                       paper(0.70, 0.38, 0.12, 0.78, 0.15)),
         evaluated_row("Baseline, 3 humanoids", "baseline_seed0", "stage1", ("env.n_humans=3",),
                       paper(0.67, 0.36, 0.07, 0.83, 0.09), versus="Baseline, 1 humanoid"),
         *boxes_rows(f"{BOXES}, 1 humanoid",
                     ((f"{BOXES}, 2 humanoids", ("env.n_humans=2",), paper(0.80, 0.41, 0.18, 0.68, 0.20)),
                      (f"{BOXES}, 3 humanoids", ("env.n_humans=3",), paper(0.70, 0.38, 0.12, 0.78, 0.15))))),
        "the paper's appendix table on multiple humans (Habitat 3.0)",
        ("", "The target is humanoid 0; the others walk their own paths (`env.n_humans`). Each SDA row is tested "
         "against SDA S2 with one humanoid, each Baseline row against the Baseline with one.", "", BOXES_NOTE)),
    "noise": Table(
        "Noisy depth, boxes and actuators (fine-tuned 1.024M frames with the noise)", 5_120_000, "Baseline, none",
        (study_row("Baseline, none", "eval_baseline", "baseline_seed0", BASELINE_PAPER),
         study_row("SDA S2, none", "eval_sda_stage2", SDA_S2, SDA_S2_PAPER),
         *(row for noise in NOISE_PAPER for row in noise_rows(noise))),
        "the paper's table 'Ablation study with RedWood Noise on the Depth Camera, and Gaussian Noise on the "
        "Bounding Box and Actuators' (Habitat 3.0)",
        ("", "Each noisy row starts from the study's seed-0 run and trains 1.024M frames more with the noise "
         "(`+sweep=table_noise_baseline`: the Baseline's policy; `+sweep=table_noise_sda`: SDA's adapter, its "
         "policy frozen as stage 2 keeps it), then is evaluated with the same noise (`conf/noise/`). Each SDA row is "
         "tested against the Baseline with the same noise, each other row against the Baseline without; `all` "
         "is depth, box and actuator noise together, where the paper's nearest row is depth + box.")),
    "orca": Table(
        "ORCA humanoids (stage 1)", BUDGET, "SDA S1",
        (Row("Baseline", "results/study/budget/baseline_seed0_1024000_stage1", None, versus="SDA S1"),
         trained_row("Baseline + ORCA", "baseline_orca", BUDGET, None, overrides=ORCA,
                     versus="Baseline"),
         replace(TRAJ20, label="SDA S1", paper=paper(0.91, 0.45, 0.39, 0.57, 0.43)),
         trained_row("SDA S1 + ORCA", "traj20_robot_orca", BUDGET, paper(0.90, 0.43, 0.38, 0.37, 0.48),
                     overrides=ORCA, versus="SDA S1")),
        "the paper's table 'Comparison of SDA performances on plain Habitat 3.0 versus the variant with ORCA' "
        "(SDA S2, Habitat 3.0)",
        ("", "Trained and evaluated with ORCA humanoids (`+sweep=table_orca`: `env.human_avoidance=orca`, "
         "`env.waypoint_radius=0.2`, as `env=orca` on the study's task); each ORCA row is tested against the same "
         "policy kind without ORCA. The paper's numbers are of SDA's stage 2.")),
    "budget": Table(
        "Training budget to 10.24M frames (stage 1)", 0, f"Baseline, {STUDY_FRAMES / 1e6:.3f}M",
        budget_rows(),
        "the paper has no such table: it trains 250M frames per run",
        ("", "Up to 5.12M frames the study's runs (`results/study/budget/`); beyond, the same runs continued "
         "5.12M frames more (`+sweep=table_budget`: their final weights, a fresh Adam optimiser at the same "
         "constant learning rate), evaluated at each weights-only snapshot. One training seed: a diagnosis of "
         "the trend, not a claim about the methods.")),
    "scenes": Table(
        "Scene repetition: the world-frame trajectory on 20 training apartments (stage 1)", STUDY_FRAMES,
        f"SDA S1 (world frame), {SCENES} apartments, in them",
        (*scene_rows("in them", IN_THEM), *scene_rows("test split", ()),
         replace(study_row(STUDY_SCENES, "eval_paper_frame_stage1", "traj20_seed0", None),
                 versus=STUDY_SCENES),  # the test split's own reference: not tested against the seen episodes
         replace(study_row("z = 0, 1,000 apartments, test split", "eval_paper_frame_zero_z", "traj20_seed0", None),
                 versus=STUDY_SCENES)),
        "the paper has no such table; it trains on HSSD's 211 scenes",
        ("", f"`+sweep=table_scenes`: the paper-frame SDA (`traj20`, the trajectory in world coordinates) and "
         f"the Baseline trained on the first {SCENES} training apartments of `env=search` "
         f"(`env.num_scenes={SCENES}`); \"in them\": 100 new episodes in those apartments "
         f"(`{' '.join(IN_THEM)}`); the 1,000-apartment rows are the study's `traj20_seed0`. z = 0 is the same "
         "policy with its latent zeroed: a policy that uses z does worse without it."),
        f"`env=search`, SDA's trajectory in world coordinates (the paper's frame); {EPISODES} episodes per row, "
        "where its label says, deterministic actions"),
}


def root() -> Path:
    return Path(__file__).resolve().parents[1]


def evaluated(row: Row, base: Path) -> bool:
    return (base / row.evaluation / "episodes.csv").is_file()


def episodes_of(row: Row, base: Path) -> dict[int, dict]:
    return read_episodes(base / row.evaluation, row.eval_run)


def frames_needed(row: Row, table: Table) -> int:
    """The frames a row's own run must reach before it can be evaluated."""
    return row.snapshot or row.frames or table.budget


def row_status(row: Row, table: Table, base: Path) -> str:
    if evaluated(row, base):
        return "evaluated"
    if not row.run:
        return "missing (an evaluation of the study's)"
    if not row.run.startswith(TABLE_RUNS):  # evaluation only: a finished run of the study's
        return "trained, not evaluated"
    if not (base / row.run).is_dir():
        return "not started"
    frames, budget = newest_frames(base / row.run), frames_needed(row, table)
    return f"training, {frames:,} of {budget:,} frames" if frames < budget else "trained, not evaluated"


def evaluate_row(row: Row, base: Path):
    """Finalize a finished run (weights only; the study's are already) and evaluate it on
    the study's test episodes with the row's settings."""
    run = base / row.run
    if not row.snapshot and not load_checkpoint(resolve_checkpoint(run)).get("finalized"):
        finalize(run)  # a snapshot is weights only already, and its run may still be training
    # paths relative to the checkout, as the study's: the episodes' "run" column names the run
    evaluate_with([f"agent={row.agent}", f"checkpoints=[{row.checkpoint}]", *STUDY_PROTOCOL, f"episodes={EPISODES}",
                   *trained_sensors(base / row.checkpoint), *row.overrides], base / row.evaluation, runs_from=base)


def cell(ours: float | None, paper: float | None) -> str:
    return ("–" if ours is None else f"{ours:.2f}") + ("" if paper is None else f" ({paper:.2f})")


def verdict(paper_diff: float, ours_diff: float, p: float) -> str:
    """Whether our difference to the reference goes the paper's way, and whether it is significant."""
    if p >= ALPHA:
        return "not significant"
    if paper_diff == 0:
        return "the paper shows no difference"
    return "the paper's direction" if (ours_diff > 0) == (paper_diff > 0) else "against the paper's direction"


def paper_of(row: Row, metric: str) -> float | None:
    return None if row.paper is None else row.paper[metric]


def test_cell(paired: dict, row: Row, reference: Row, metric: str) -> str:
    """Our paired difference and p; beside it the paper's difference and whether ours goes its way."""
    ours = f"{paired['diff']:+.2f}"
    if row.paper is None or reference.paper is None:
        return f"{ours}, p {paired['p']:.2g}" + (": not significant" if paired["p"] >= ALPHA else "")
    paper_diff = row.paper[metric] - reference.paper[metric]
    return f"{ours} (paper {paper_diff:+.2f}), p {paired['p']:.2g}: {verdict(paper_diff, paired['diff'], paired['p'])}"


def budget_words(table: Table) -> str:
    return f"{table.budget:,} frames of stage 1" if table.budget else "stage 1 for the frames its label gives"


def has_paper(table: Table) -> bool:
    return any(row.paper for row in table.rows)


def paper_words(table: Table) -> str:
    if has_paper(table):
        return f"Each cell: ours (the paper's, from {table.paper_source})."
    return f"Ours only ({table.paper_source})."


def render(table: Table, base: Path) -> str:
    by_label = {r.label: r for r in table.rows}
    reference = by_label[table.reference]
    lines = [f"### {table.title}", "",
             f"Seed 0 of each row, {budget_words(table)}, {table.setup}. {paper_words(table)} "
             "Regenerate: `python -m study.paper_tables write`.", "",
             "| row | " + " | ".join(PAPER_METRICS) + " |", "|---|" + "---|" * len(PAPER_METRICS)]
    tests = []
    for row in table.rows:
        if not evaluated(row, base):
            lines.append(f"| {row.label} | " + " | ".join(cell(None, paper_of(row, m)) for m in PAPER_METRICS) + " |")
            tests.append(f"| {row.label} | not run yet |" + " |" * (len(PAPER_METRICS) - 1))
            continue
        episodes = episodes_of(row, base)
        means = {m: sum(e[m] for e in episodes.values()) / len(episodes) for m in PAPER_METRICS}
        lines.append(f"| {row.label} | " + " | ".join(cell(means[m], paper_of(row, m)) for m in PAPER_METRICS) + " |")
        versus = by_label[row.versus or table.reference]
        if row is versus or not evaluated(versus, base):
            continue
        try:
            paired = {r["metric"]: r for r in paired_rows(episodes, episodes_of(versus, base))}
        except ValueError as err:
            raise ValueError(f"table {table.title!r}: row {row.label!r} against {versus.label!r}: {err}") from None
        label = row.label if versus is reference else f"{row.label} vs {versus.label}"
        tests.append(f"| {label} | " + " | ".join(test_cell(paired[m], row, versus, m) for m in PAPER_METRICS) + " |")
    differences = "difference, the paper's difference, p" if has_paper(table) else "difference, p"
    lines += ["", f"Paired t-tests against {reference.label} (or the row named) over the same episodes "
              f"({differences}; CR is better when lower):", "",
              "| row | " + " | ".join(PAPER_METRICS) + " |", "|---|" + "---|" * len(PAPER_METRICS), *tests]
    trained = {}  # run -> the first row evaluating it (a run evaluated at several snapshots is listed once)
    for row in table.rows:
        if row.run.startswith(TABLE_RUNS) and evaluated(row, base):
            trained.setdefault(row.run, row.label)
    if trained:
        lines += ["", "Runs trained for this table (wall time from each start of the run to the last checkpoint "
                  "it wrote, pauses between a stop and its resume left out, other jobs beside it included; "
                  "the training loop's own time in brackets):", "",
                  *(f"* {label}: `{run}`, {run_record(base / run)}" for run, label in trained.items())]
    return "\n".join([*lines, *table.notes, ""])


def run_record(run: Path) -> str:
    """Frames, wall time and machine of a table's run, from its own ``train.log``, CSV log
    and ``run_info.json``. The wall time adds up, for each start of the run (the log's
    first line, then each ``resumed from``), the time to the last checkpoint it wrote: a
    pause between a stop and its resume is left out, other jobs beside the run are in it.
    The training loop's own time (the sum of its batch times,
    sda.eval.compute.training_seconds) also leaves out start-ups and checkpoints."""
    info = json.loads((run / "run_info.json").read_text())
    lines = [line for line in (run / "train.log").read_text().splitlines() if line.startswith("[20")]
    saved = [i for i, line in enumerate(lines) if re.search(r"checkpoint \S+\.pt\b", line)]
    starts = [0, *(i for i, line in enumerate(lines) if i and " - resumed from " in line)]
    seconds = 0.0
    for start, following in zip(starts, [*starts[1:], len(lines)]):
        kept = [i for i in saved if start <= i < following]  # what a start left for the next one
        seconds += (stamp(lines[kept[-1]]) - stamp(lines[start])).total_seconds() if kept else 0.0
    minutes = seconds / 60
    loop = training_seconds(run)[1]
    in_loop = f" ({loop[-1] / 60:.0f} min in the training loop)" if len(loop) else ""
    return (f"{newest_frames(run):,} frames in {minutes:.0f} min{in_loop} on {info['machine']}, "
            f"{info['threads']} thread(s)")


def stamp(line: str) -> datetime:
    return datetime.strptime(line[1:20], "%Y-%m-%d %H:%M:%S")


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
    parser = argparse.ArgumentParser(prog="python -m study.paper_tables", description=__doc__.split("\n\n")[0])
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
