"""One way to evaluate any agent on fixed episodes: ids 0..N-1 of a split.

Trained agents are given one checkpoint per training seed; the heuristic expert and the
random policy run once per seed in ``seeds``. Every run plays the same episodes, through
the same loop (``evaluate_policy``). Returns the per-episode rows (with the run they
belong to) and a summary: each metric's mean per run, then the mean and standard
deviation of those over runs (training seeds).
"""

from __future__ import annotations

import csv
import dataclasses
import io
import json
import logging
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sda.checkpoint import write_files_atomically
from sda.config import EvalConfig, apply_threads, eval_config, register_configs
from sda.envs.evaluation import evaluate_policy
from sda.envs.recording import record_policy_episode, write_video
from sda.eval.agents import AGENTS, TRAINED_AGENTS
from sda.eval.tables import TABLE_METRICS
from sda.resources import config_dirs
from sda.sim.metrics import METRIC_NAMES

log = logging.getLogger(__name__)
# How the study, its tables and the zoo evaluate every policy: conf/protocol/study.yaml, the
# calibrated task's test split, 10 sub-envs at a time (the committed CSVs are bit-exact at
# that batch shape and thread count)
STUDY_PROTOCOL = ("+protocol=study",)


def runs_of(cfg: EvalConfig) -> list:
    """The runs to evaluate (checkpoints or seeds), checked against the agent."""
    if cfg.agent not in AGENTS:
        raise ValueError(f"agent={cfg.agent!r} is unknown; expected one of {sorted(AGENTS)}")
    trained = cfg.agent in TRAINED_AGENTS
    if trained and not cfg.checkpoints:
        raise ValueError(f"agent={cfg.agent} needs checkpoints=[PATH, ...] (one stage run directory or file per seed)")
    if not trained and cfg.checkpoints:
        raise ValueError(f"agent={cfg.agent} is scripted and takes seeds=[...], not checkpoints")
    if cfg.transforms.given() and not trained:
        raise ValueError(f"transforms.* noise overrides {cfg.transforms.given()} apply to trained agents; "
                         f"agent={cfg.agent} reads the simulator directly")
    if cfg.hold_every and cfg.agent != "stage2":
        raise ValueError(f"hold_every={cfg.hold_every} applies to agent=stage2 only (the adapter's latent)")
    runs = list(cfg.checkpoints) if trained else list(cfg.seeds)
    if len({str(r) for r in runs}) != len(runs):
        raise ValueError(f"each run must be given once, got {runs}")
    return runs


def summarize(rows: list[dict]) -> dict:
    """Mean of each metric over episodes (NaN-aware: FD only counts found episodes)."""
    out = {}
    for k in METRIC_NAMES:
        values = np.array([r[k] for r in rows], dtype=np.float64)
        out[k] = float(values[~np.isnan(values)].mean()) if (~np.isnan(values)).any() else float("nan")
    return out


def evaluate_with(overrides, out: Path | None = None, runs_from: Path | None = None) -> tuple[list[dict], dict]:
    """``evaluate.py OVERRIDES`` in this process: the same config (composed by Hydra from
    ``conf/evaluate.yaml``), threads and evaluation, without a Hydra run directory or a
    second Python start; the rows and summary, also written to ``out`` (``episodes.csv``,
    ``summary.json`` and ``evaluate.log`` naming the command) when given. Relative
    checkpoint paths are taken from ``runs_from`` (default: the current directory, as the
    command line takes them) and name their runs as given, in the rows' "run" column."""
    from hydra import compose, initialize_config_dir

    register_configs()
    with initialize_config_dir(str(config_dirs()[0]), version_base=None):
        cfg = eval_config(compose("evaluate", list(overrides)))
    apply_threads(cfg.threads)
    rows, summary = evaluate(cfg, runs_from)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        write_evaluation(out, rows, summary)
        (out / "evaluate.log").write_text(f"python -m sda.eval {' '.join(overrides)}\n")
    return rows, summary


def evaluate(cfg: EvalConfig, runs_from: Path | None = None) -> tuple[list[dict], dict]:
    """Every run of ``cfg`` on episodes 0..episodes-1; relative checkpoint paths from
    ``runs_from`` (default: the current directory), each row naming its run as given."""
    runs = runs_of(cfg)
    ids = list(range(cfg.episodes))
    if cfg.num_envs > cfg.episodes:  # each sub-env costs a simulator and its memory
        log.warning("num_envs=%d is more than the %d episodes: using %d envs", cfg.num_envs, cfg.episodes,
                    cfg.episodes)
        cfg = dataclasses.replace(cfg, num_envs=cfg.episodes)
    rows: list[dict] = []
    bar = tqdm(total=len(runs) * cfg.episodes, unit="episode", disable=not cfg.progress)
    for run in runs:
        source = Path(runs_from) / run if runs_from is not None and cfg.agent in TRAINED_AGENTS else run
        env, policy = AGENTS[cfg.agent](source, cfg)(cfg.env, cfg.num_envs)
        try:
            result = evaluate_policy(env, policy, ids, progress=lambda r: bar.update())
        finally:
            env.close()
        rows += [{"run": str(run)} | r for r in result]
    bar.close()
    return rows, summary_of(rows, cfg.agent, cfg.env.split, cfg.episodes, cfg.transforms.given())


def summary_of(rows: list[dict], agent: str, split: str, episodes: int, transform_overrides: dict) -> dict:
    """The summary of per-episode rows: each run's means (runs in the rows' order), then
    the mean and standard deviation of those over runs (training seeds)."""
    runs = list(dict.fromkeys(r["run"] for r in rows))
    per_run = {run: summarize([r for r in rows if r["run"] == run]) for run in runs}
    missed = sum(not r["start_rules_met"] for r in rows)
    if missed:
        log.warning("%d of %d episodes started outside env.min_start_distance/max_start_distance/start_hidden "
                    "(no start in their scene meets them; start_rules_met=0 in episodes.csv)", missed, len(rows))
    return {"agent": agent, "split": split, "episodes": episodes, "transform_overrides": transform_overrides,
            "start_rules_missed": missed, "per_run": per_run,
            "mean": {k: float(np.mean([p[k] for p in per_run.values()])) for k in METRIC_NAMES},
            "std": {k: float(np.std([p[k] for p in per_run.values()], ddof=1)) if len(runs) > 1 else 0.0
                    for k in METRIC_NAMES}}


EVALUATION_FILES = ("episodes.csv", "summary.json")


def write_evaluation(out: Path, rows: list[dict], summary: dict):
    """``episodes.csv`` (one row per episode and run) and ``summary.json`` in ``out``,
    both or neither (``write_files_atomically``: a full disk leaves nothing behind that
    would block the directory)."""
    table = io.StringIO(newline="")
    writer = csv.DictWriter(table, fieldnames=list(rows[0]))
    writer.writeheader()
    writer.writerows(rows)
    write_files_atomically(dict(zip((Path(out) / name for name in EVALUATION_FILES),
                                    (table.getvalue(), json.dumps(summary, indent=2)))))


def read_evaluation(folder: Path) -> tuple[list[dict], dict]:
    """What ``write_evaluation`` wrote: the rows (``read_episode_rows``) and the summary."""
    return read_episode_rows(folder), read_summary(folder)


def read_episode_rows(folder: Path) -> list[dict]:
    """An evaluation's ``episodes.csv``: numbers as floats (a float's CSV text reads back
    exactly), "run" and text columns (the failure cause) as text."""
    with open(Path(folder) / "episodes.csv") as f:
        return [{k: v if k == "run" else _number_or_text(v) for k, v in r.items()} for r in csv.DictReader(f)]


def read_summary(folder: Path) -> dict:
    """An evaluation's ``summary.json``, or an error that names the file and what is wrong."""
    path = Path(folder) / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path} is not valid JSON ({'empty' if not path.read_text().strip() else err}): "
                         "evaluate into that directory again") from None
    missing = [k for k in ("per_run", "split", "episodes") if not isinstance(summary, dict) or k not in summary]
    if missing:
        raise ValueError(f"{path} is not an evaluate.py summary (it lacks {missing})")
    per_run, episodes = summary["per_run"], summary["episodes"]
    if not isinstance(episodes, int) or isinstance(episodes, bool):
        raise ValueError(f"{path}: 'episodes' is {episodes!r} ({type(episodes).__name__}), not a whole number")
    if not isinstance(per_run, dict) or not per_run:
        raise ValueError(f"{path}: 'per_run' holds no run's metrics ({per_run!r}): evaluate into that directory again")
    for run, means in per_run.items():
        bad = [k for k in TABLE_METRICS if not isinstance(means, dict) or not _is_number(means.get(k))]
        if bad:
            raise ValueError(f"{path}: run {run!r} lacks a number for {bad}: evaluate into that directory again")
    return summary


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _number_or_text(value: str) -> float | str:
    try:
        return float(value)
    except ValueError:
        return value


def record_videos(cfg: EvalConfig, out_dir: Path) -> list[Path]:
    """Top-down GIFs of the episodes ``cfg.videos`` as played by the first run of the agent."""
    build = AGENTS[cfg.agent](runs_of(cfg)[0], cfg)
    paths = []
    for eid in cfg.videos:
        env, policy = build(cfg.env, 1)
        try:
            scene, frames = record_policy_episode(env, policy, int(eid))
        finally:
            env.close()
        paths.append(write_video(scene, frames, Path(out_dir) / f"{cfg.agent}_episode{int(eid)}.gif",
                                 hfov_deg=cfg.env.hfov_deg, max_depth=cfg.env.max_depth))
    return paths
