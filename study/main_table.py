"""Evaluate a comparison of the paper's Table 1 and print its table: every finished run of
its sweeps on the same 100 test episodes, deterministic actions, then ``sda.eval.report``
with Welch's t-test of SDA stage 2 against each row, the interquartile mean with 95 %
stratified-bootstrap intervals, and the paper's Table 1 beside it.

Two comparisons (``--study``), each with its sweeps, rows, committed folder and protocol:

* ``habitat`` (the default), the main comparison on Habitat's task: ``sweeps/habitat_main.yaml``
  (stage 1, 10.24M frames, ``+recipe=habitat_task``) and ``habitat_main_stage2{,_boxes}``,
  evaluated with ``+protocol=habitat`` into ``results/habitat_main/``;
* ``search``, the study on the calibrated task: ``sweeps/study.yaml`` (5.12M frames),
  ``study_stage2.yaml``, then the diagnosis rows ``study_stage2_boxes``,
  ``study_stage2_dagger``, ``study_paper_frame`` and ``study_hgps``, evaluated with
  ``+protocol=study`` into ``results/study/``.

    python train.py -m +sweep=habitat_main hydra/launcher=local resume=auto   # stage 1 (stop and restart at will)
    python train.py -m +sweep=habitat_main_stage2 resume=auto                 # then stage 2 on each SDA run
    python -m study.main_table              # evaluates what is new, keeps the rest
    python -m study.main_table --study search --redo     # the calibrated study, every row again
    python -m study.main_table --episodes 20 env.max_steps=500   # a quick look, in outputs/
    python -m study.main_table --budget     # seed 0 of each row at every snapshot, paired tests

The jobs are those of the sweep files, seed by seed; each runs in its own directory under
the study's folder. A finished run is kept weights-only (``python -m sda.checkpoint
finalize RUN``) before its checkpoint is committed.

Only a study's own settings (100 episodes, no override that changes a number) write to its
committed folder; any other call writes to ``outputs/study_eval/<study>_<settings>`` (or
``--out DIR``). Each evaluation records its settings, and a call never replaces one made
with other settings unless ``--replace`` says so.

A row is evaluated over its finished training seeds into ``eval_ROW``: a seed that finished
since is evaluated alone (one ``evaluate.py`` call) and its episodes are added to those of
the seeds evaluated before, which are kept (deterministic actions on the same episodes give
the same numbers again). Unfinished runs are named and left out. The summary (mean ± std
over seeds, ``summary.md``, and the README's block for the study) is written from whatever
rows are evaluated; the table with the tests once the reference row has a finished run.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import shutil
from pathlib import Path

import numpy as np
from omegaconf import OmegaConf

from sda.checkpoint import frames_of, newest_frames
from sda.eval.paired import paired_rows, paired_table, read_episodes
from sda.eval.plots import compare_runs, read_curve
from sda.eval.report import report as report_table
from sda.eval.report import seed_means
from sda.eval.runner import STUDY_PROTOCOL, evaluate_with, read_evaluation, read_summary, summary_of, write_evaluation
from sda.eval.tables import welch
from sda.models.loading import trained_sensors
from sda.resources import config_dirs
from sda.sim.metrics import PAPER_METRICS
from study.readme import replace_block

ROOT = Path(__file__).resolve().parents[1]  # the checkout: its results/ and runs


@dataclasses.dataclass(frozen=True)
class Job:
    sweep: str
    exp: str
    seed: int
    run_dir: Path
    total_frames: int
    needs: Path | None  # a stage-1 run that must be finished first

    def done(self) -> bool:
        return newest_frames(self.run_dir) >= self.total_frames


def sweep_jobs(name: str) -> list[Job]:
    """The jobs of one sweep file, from its sweeper params and its run-directory pattern."""
    cfg = OmegaConf.to_container(OmegaConf.load(config_dirs()[1] / f"{name}.yaml"))  # unresolved ${...}
    sweep, params = cfg["hydra"]["sweep"], cfg["hydra"]["sweeper"]["params"]
    pattern = f"{sweep['dir']}/{sweep['subdir']}"
    jobs = []
    for seed in str(params["seed"]).split(","):
        for exp in str(params["+exp"]).split(","):
            fill = {"${exp_name}": exp, "${seed}": seed}  # exp_name is the exp file's name in every row

            def filled(text: str, fill=fill) -> Path:
                for key, value in fill.items():
                    text = text.replace(key, value)
                return ROOT / text

            stage1 = cfg.get("stage1_checkpoint")
            jobs.append(Job(name, exp, int(seed), filled(pattern), int(cfg["total_frames"]),
                            filled(stage1) if stage1 else None))
    return jobs


# table row -> (its eval directory, the runs' exp (run directory prefix), evaluated agent)
ROWS = {
    "Baseline": ("baseline", "baseline", "stage1"),
    "Baseline+Proximity": ("proximity", "proximity", "stage1"),
    "SDA S1 (GT traj)": ("sda_stage1", "traj20_robot", "stage1"),
    "no adaptation": ("zero_z", "traj20_robot", "stage1_zero_z"),
    "SDA S2": ("sda_stage2", "traj20_robot_stage2", "stage2"),
    "SDA S2, DAgger mix + relative loss": ("sda_stage2_dagger", "traj20_robot_stage2_dagger", "stage2"),
    "SDA S2, DAgger mix + relative + boxes": ("sda_stage2_boxes", "traj20_robot_stage2_boxes", "stage2"),
    "SDA S1, paper frame": ("paper_frame_stage1", "traj20", "stage1"),
    "no adaptation, paper frame": ("paper_frame_zero_z", "traj20", "stage1_zero_z"),
    "Baseline (GT hGPS)": ("baseline_hgps", "baseline_hgps", "stage1"),  # the paper's name for it
}
REFERENCE = "SDA S2"


@dataclasses.dataclass(frozen=True)
class Study:
    """One comparison: the sweeps that train its runs, its rows (names of ``ROWS``), the
    folder its runs and evaluations are committed in, and the ``evaluate.py`` overrides
    that name its test episodes."""
    name: str  # ``--study NAME``
    main: tuple[str, ...]  # sweeps interleaved seed by seed
    later: tuple[str, ...]  # diagnosis sweeps, after all of the main ones
    rows: tuple[str, ...]
    committed: Path
    protocol: tuple[str, ...]


STUDIES = {study.name: study for study in (
    Study("habitat", ("habitat_main", "habitat_main_stage2"), ("habitat_main_stage2_boxes",),
          ("Baseline", "Baseline+Proximity", "SDA S1 (GT traj)", "no adaptation", "SDA S2",
           "SDA S2, DAgger mix + relative + boxes"),
          ROOT / "results" / "habitat_main", ("+protocol=habitat",)),
    # boxes first among the diagnosis rows: the best stage 2 there; the optional privileged
    # Baseline (hGPS) last
    Study("search", ("study", "study_stage2"),
          ("study_stage2_boxes", "study_stage2_dagger", "study_paper_frame", "study_hgps"),
          tuple(ROWS), ROOT / "results" / "study", STUDY_PROTOCOL),
)}


def study_queue(study: Study) -> list[Job]:
    """The study's jobs: its main sweeps interleaved seed by seed, then its later ones."""
    jobs = [job for name in study.main for job in sweep_jobs(name)]
    jobs.sort(key=lambda job: (job.seed, study.main.index(job.sweep)))  # stable: rows keep their sweep order
    return jobs + [job for name in study.later for job in sweep_jobs(name)]


# The study's bar, judged on S and SPS (it names those; F and ES, where SDA's lead is on
# this task, are judged alike) for every stage-2 row: stage 1 above the Baseline (Welch
# p < GOAL_ALPHA), stage 2 recovering at least half of that gap, stage 2 above z = 0.
GOAL_METRICS, GOAL_ALPHA, GOAL_SHARE = ("S", "SPS", "F", "ES"), 0.05, 0.5
STAGE1, BASELINE, ZERO_Z = "SDA S1 (GT traj)", "Baseline", "no adaptation"
# --budget: the stage-1 rows evaluated at every snapshot, and the pairs tested episode by episode
BUDGET_ROWS = {"SDA S1 (GT traj)": ("traj20_robot", "stage1"), "no adaptation": ("traj20_robot", "stage1_zero_z"),
               "Baseline": ("baseline", "stage1"), "Baseline+Proximity": ("proximity", "stage1")}
BUDGET_PAIRS = (("SDA S1 (GT traj)", "Baseline"), ("SDA S1 (GT traj)", "no adaptation"))


STUDY_EPISODES = 100
# evaluate.py overrides that change how, not what, is evaluated: the episodes and agents stay the
# same, and the metrics at most by float rounding (thread count and batch shape; docs/reliability.md)
NEUTRAL_KEYS = ("threads", "progress", "num_envs")


def settings_of(episodes: int, overrides=()) -> dict:
    """What an evaluation's numbers depend on: the episode count and every override but
    the ``NEUTRAL_KEYS``."""
    kept = sorted(o for o in overrides if o.split("=", 1)[0].lstrip("+") not in NEUTRAL_KEYS)
    return {"episodes": episodes, "overrides": kept}


def default_out(study: str, episodes: int, overrides=()) -> Path:
    """The study's committed folder for its own settings, else a folder of ``outputs/``
    named after them: a quick look can never replace the committed evaluations."""
    settings = settings_of(episodes, overrides)
    if settings == settings_of(STUDY_EPISODES):
        return STUDIES[study].committed
    tag = f"{study}_episodes{episodes}"
    if settings["overrides"]:
        tag += "_" + hashlib.sha1(" ".join(settings["overrides"]).encode()).hexdigest()[:8]
    return ROOT / "outputs" / "study_eval" / tag


def held_settings(eval_dir: Path) -> dict | None:
    """The settings of the evaluation ``eval_dir`` holds (None: none). Evaluations from
    before settings were recorded were made with the study's (no override)."""
    summary = eval_dir / "summary.json"
    if not summary.is_file():
        return None
    held = read_summary(eval_dir)
    return held.get("settings") or settings_of(held["episodes"])


def check_replaceable(eval_dir: Path, settings: dict, replace: bool) -> None:
    """Refuse to replace an evaluation made with other settings, unless asked to."""
    held = held_settings(eval_dir)
    if held is not None and held != settings and not replace:
        raise SystemExit(f"{eval_dir} holds an evaluation with {held['episodes']} episodes and overrides "
                         f"{held['overrides']}, and this call asks for {settings['episodes']} and "
                         f"{settings['overrides']}: evaluate elsewhere (--out DIR), or pass --replace to replace it")


def shown(path: Path) -> str:
    """A run directory as evaluations record it: relative to the repository when inside it."""
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def finished_runs(prefix: str, jobs) -> tuple[list[str], list[str]]:
    """(finished, unfinished) run directories of one row."""
    mine = [job for job in jobs if job.run_dir.name.rsplit("_seed", 1)[0] == prefix]
    return [shown(j.run_dir) for j in mine if j.done()], [shown(j.run_dir) for j in mine if not j.done()]


def evaluated_runs(eval_dir: Path, settings: dict) -> list[str]:
    """The runs ``eval_dir`` holds evaluations of, made with ``settings`` (none if it holds
    an evaluation with other settings)."""
    if held_settings(eval_dir) != settings:
        return []
    return sorted(seed_means(eval_dir))


def evaluate(eval_dir: Path, agent: str, runs: list[str], episodes: int, overrides=(), kept=(),
             protocol=STUDY_PROTOCOL):
    """Evaluate ``runs`` into a fresh directory beside ``eval_dir``, add the episodes of the
    ``kept`` runs ``eval_dir`` already holds, and only then replace it, so an interrupted
    evaluation never costs the previous one and a new seed costs only its own episodes."""
    fresh = eval_dir.with_name(eval_dir.name + ".new")
    shutil.rmtree(fresh, ignore_errors=True)  # a partial one from an interrupted call
    # the runs are named from the checkout, in the episodes' "run" column too
    rows, summary = evaluate_with([f"agent={agent}", f"checkpoints=[{','.join(runs)}]", *protocol,
                                   f"episodes={episodes}", *trained_sensors(ROOT / runs[0]), *overrides], fresh,
                                  runs_from=ROOT)
    if kept:
        old_rows, _ = read_evaluation(eval_dir)
        rows = [r for r in old_rows if r["run"] in kept] + rows
        summary = summary_of(rows, summary["agent"], summary["split"], episodes, summary["transform_overrides"])
        log = fresh / "evaluate.log"  # the kept runs' log first: where every number came from
        log.write_text((eval_dir / "evaluate.log").read_text() + log.read_text())
    write_evaluation(fresh, rows, summary | {"settings": settings_of(episodes, overrides)})
    shutil.rmtree(eval_dir, ignore_errors=True)
    fresh.rename(eval_dir)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m study.main_table", description=__doc__.split("\n\n")[0])
    parser.add_argument("--study", choices=sorted(STUDIES), default="habitat",
                        help="habitat: the main comparison on Habitat's task; search: the study on env=search")
    parser.add_argument("--episodes", type=int, default=100)
    parser.add_argument("--redo", action="store_true", help="evaluate every row again")
    parser.add_argument("overrides", nargs="*", help="more evaluate.py overrides, e.g. env.max_steps=500 for a "
                        "quick look (the evaluations then differ from the study's: use --redo afterwards)")
    parser.add_argument("--budget", action="store_true",
                        help="instead: every snapshot of each row's seed-0 run, and paired tests per budget")
    parser.add_argument("--out", type=Path, help="where the evaluations and tables go (default: the study's "
                        "committed folder for its settings, outputs/study_eval/<study>_<settings> for any other)")
    parser.add_argument("--replace", action="store_true",
                        help="replace evaluations in --out that were made with other settings")
    args = parser.parse_args(argv)
    study = STUDIES[args.study]
    out = args.out or default_out(args.study, args.episodes, args.overrides)
    print(f"evaluations and tables: {shown(out)}", flush=True)
    if args.budget:
        print(budget_report(study, out, args.episodes, args.overrides, replace=args.replace))
        return
    report = study_table(study, study_queue(study), out, args.episodes, args.redo, args.overrides, args.replace)
    print(report or f"no table yet: the reference row {REFERENCE!r} has no finished run "
          f"(the evaluated rows' summary: {shown(out)}/summary.md)")


def study_table(study: Study, jobs, out: Path, episodes: int = STUDY_EPISODES, redo: bool = False, overrides=(),
                replace: bool = False) -> str:
    """Evaluate the rows' finished runs where needed and write the summary of the evaluated
    rows (``out/summary.md``, and the README's block when ``out`` is the committed folder);
    return the table (also ``out/table.md``), or "" while the reference row has no
    finished run."""
    settings = settings_of(episodes, overrides)
    out.mkdir(parents=True, exist_ok=True)
    table, stage1 = {}, []
    for name in study.rows:
        eval_name, prefix, agent = ROWS[name]
        done, unfinished = finished_runs(prefix, jobs)
        if unfinished:
            print(f"{name}: left out, unfinished: {', '.join(unfinished)}")
        if not done:
            continue
        eval_dir = out / f"eval_{eval_name}"
        check_replaceable(eval_dir, settings, replace)
        held = [] if redo else evaluated_runs(eval_dir, settings)
        if held != sorted(done):
            new = [run for run in done if run not in held]
            kept = [run for run in done if run in held] if new else []
            new = new or done  # a run was taken out of the row: every run again
            print(f"{name}: evaluating {', '.join(new)} on {episodes} test episodes", flush=True)
            evaluate(eval_dir, agent, new, episodes, overrides, kept, study.protocol)
        table[name] = eval_dir
        stage1 += [ROOT / run for run in done] if agent == "stage1" else []
    per_run = {name: seed_means(folder) for name, folder in table.items()}
    if per_run:
        draw_heldout(stage1, heldout_figure(study, out))
        summary = summary_table(per_run)
        (out / "summary.md").write_text(summary)
        if out == study.committed:
            replace_block(*readme_markers(study), summary)
    if REFERENCE not in table:
        return ""
    report = report_table(table, REFERENCE, paper="table1", iqm=True) + "\n"
    report += "\n" + goals_table({name: list(runs.values()) for name, runs in per_run.items()}) + "\n"
    report += "\n" + seeds_table(per_run) + "\n"
    (out / "table.md").write_text(report)
    return report


HELDOUT_PANELS = (("heldout/S", "held-out S"), ("heldout/F", "held-out F"), ("heldout/ES", "held-out ES"))


def draw_heldout(runs: list[Path], figure: Path) -> None:
    """Draw the held-out curves of the runs that logged them (trained with ``eval_every``
    > 0); where none did (the env=search study's runs), no figure is written."""
    logged = [run for run in runs if len(read_curve(run, HELDOUT_PANELS[0][0])[0])]
    if logged:
        compare_runs(logged, figure, panels=HELDOUT_PANELS)
    else:
        print(f"no finished stage-1 run logged {HELDOUT_PANELS[0][0]}: {figure} not drawn")


def heldout_figure(study: Study, out: Path) -> Path:
    """Where the held-out curves of the study's finished stage-1 runs go (each run's own
    evaluation on val episodes at every ``eval_every``): the docs' assets for the
    committed evaluations (``docs/assets/<folder>_heldout.png``), else ``out``."""
    return ROOT / "docs" / "assets" / f"{study.committed.name}_heldout.png" if out == study.committed else (
        out / "heldout.png")


def readme_markers(study: Study) -> tuple[str, str]:
    """The comments around a study's results block in the README."""
    return (f"<!-- results: python -m study.main_table --study {study.name} writes this block -->",
            "<!-- results end -->")


def summary_table(per_run: dict[str, dict[str, dict]]) -> str:
    """The study's rows in five metrics, mean ± std over training seeds: the README's
    results summary (``summary.md``)."""
    lines = ["| row | seeds | " + " | ".join(PAPER_METRICS) + " |", "|---|---|" + "---|" * len(PAPER_METRICS)]
    for name, runs in per_run.items():
        cells = []
        for k in PAPER_METRICS:
            values = np.array([means[k] for means in runs.values()])
            cells.append(f"{values.mean():.2f}" + (f" ± {values.std(ddof=1):.2f}" if len(values) > 1 else ""))
        lines.append(f"| {name} | {len(runs)} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def seeds_table(per_run: dict[str, dict[str, dict]]) -> str:
    """Every training seed of every row on its own line (row -> its summary's ``per_run``:
    run -> metric means)."""
    lines = ["| row | run | " + " | ".join(PAPER_METRICS) + " |", "|---|---|" + "---|" * len(PAPER_METRICS)]
    for name, runs in per_run.items():
        for run, means in runs.items():
            cells = " | ".join(f"{means[k]:.2f}" for k in PAPER_METRICS)
            lines.append(f"| {name} | {Path(run).name} | {cells} |")
    return "Each training seed (means over the test episodes):\n\n" + "\n".join(lines)


def goals_table(rows: dict[str, list[dict]]) -> str:
    """The study's three goals per stage-2 row and metric, from one summary per training
    seed: stage 1 − Baseline (Welch p), the share of that gap stage 2 recovers, and stage
    2 − z = 0 (Welch p); a goal is met at p < GOAL_ALPHA (share >= GOAL_SHARE). Needs
    two seeds of a row for its test; fewer: "n/a"."""
    def mean(name, metric):
        return sum(s[metric] for s in rows[name]) / len(rows[name])

    def test(a, b, metric):
        if len(rows[a]) < 2 or len(rows[b]) < 2:
            return mean(a, metric) - mean(b, metric), float("nan")
        return mean(a, metric) - mean(b, metric), welch([s[metric] for s in rows[a]], [s[metric] for s in rows[b]])[1]

    def verdict(diff, p):
        return "n/a" if p != p else ("met" if diff > 0 and p < GOAL_ALPHA else "not met")

    if not all(name in rows for name in (STAGE1, BASELINE, ZERO_Z)):
        return "(the goals need the rows SDA S1, Baseline and no adaptation)"
    lines = ["| stage-2 row | metric | S1 − Baseline (Welch p) | | S2's share of that gap | | S2 − z = 0 (Welch p) | |",
             "|---|---|---|---|---|---|---|---|"]
    gaps = {metric: test(STAGE1, BASELINE, metric) for metric in GOAL_METRICS}  # the same for every stage-2 row
    for name in [n for n in rows if n.startswith(REFERENCE)]:
        for metric in GOAL_METRICS:
            gap, p_gap = gaps[metric]
            share = (mean(name, metric) - mean(BASELINE, metric)) / gap if gap else float("nan")
            lead, p_lead = test(name, ZERO_Z, metric)
            lines.append(f"| {name} | {metric} | {gap:+.2f} (p {p_gap:.2g}) | {verdict(gap, p_gap)} | {share:.2f} | "
                         f"{'met' if share >= GOAL_SHARE else 'not met'} | {lead:+.2f} (p {p_lead:.2g}) | "
                         f"{verdict(lead, p_lead)} |")
    return ("The study's goals on S and SPS, F and ES judged alike (Welch's t-test over training seeds, p < 0.05; "
            "share = (S2 − Baseline) / (S1 − Baseline), goal >= 0.5):\n\n" + "\n".join(lines))



def budget_report(study: Study, out: Path, episodes: int = STUDY_EPISODES, overrides=(),
                  seed: int = 0, replace: bool = False, runs: Path | None = None) -> str:
    """Does the gap grow with the training budget? Each row's run of ``seed`` (under
    ``runs``, default the study's committed folder) evaluated at every weights-only snapshot (``snapshot_every``) into
    ``out/budget/``, then per budget a paired t-test over the same episodes for each of
    ``BUDGET_PAIRS`` (one training seed: a diagnosis, not a claim); written to ``out/budget.md``."""
    settings = settings_of(episodes, overrides)
    runs = runs or study.committed
    evaluations: dict[int, dict[str, Path]] = {}
    for name, (prefix, agent) in BUDGET_ROWS.items():
        for snapshot in sorted((runs / f"{prefix}_seed{seed}" / "checkpoints" / "snapshots").glob("ckpt_*.pt")):
            frames = frames_of(snapshot)
            eval_dir = out / "budget" / f"{prefix}_seed{seed}_{frames}_{agent}"
            check_replaceable(eval_dir, settings, replace)
            if held_settings(eval_dir) != settings:
                print(f"{name} at {frames:,} frames: evaluating on {episodes} test episodes", flush=True)
                evaluate(eval_dir, agent, [shown(snapshot)], episodes, overrides, protocol=study.protocol)
            evaluations.setdefault(frames, {})[name] = eval_dir
    sections = []
    for frames, rows in sorted(evaluations.items()):
        for a, b in BUDGET_PAIRS:
            if a in rows and b in rows:
                table = paired_table(a, b, paired_rows(read_episodes(rows[a]), read_episodes(rows[b])))
                sections.append(f"### {a} vs {b}, {frames:,} frames (seed {seed})\n\n{table}")
    report = "\n\n".join(sections) or "no budget has both rows of a pair evaluated yet"
    (out / "budget.md").write_text(report + "\n")
    return report


if __name__ == "__main__":
    main()
