"""The study's tools: finalizing a finished run, the study's jobs, and its evaluation
(``python -m study.main_table``)."""

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from sda.checkpoint import finalize, load_checkpoint, newest_frames
from sda.models.loading import load_agent
from study import main_table as evaluate_study
from tests.test_train import trainer

ROOT = Path(__file__).resolve().parent.parent


def test_finalize_keeps_the_newest_weights_without_optimiser_and_resume_is_a_no_op(tmp_path):
    t = trainer(tmp_path, frames=128)
    t.train()
    assert newest_frames(tmp_path) == 128
    full = t.checkpoints.latest().stat().st_size
    path = finalize(tmp_path)
    assert [p.name for p in t.checkpoints.all()] == ["ckpt_000000000128.pt"]
    state = load_checkpoint(path)
    assert "optimizer" not in state and state["finalized"] and path.stat().st_size < full / 2
    agent = load_agent(tmp_path, "stage1")  # evaluation and stage 2 load it as before
    for a, b in zip(agent.stage1.modules.state_dict().values(), t.agent.modules.state_dict().values()):
        assert a.equal(b)
    same = trainer(tmp_path, frames=128)
    same.resume()
    same.train()  # nothing left: no new checkpoint, no error
    assert [p.name for p in same.checkpoints.all()] == ["ckpt_000000000128.pt"]
    with pytest.raises(ValueError, match="finalized end of a run at 128 frames.*init_from="):
        trainer(tmp_path, frames=256).resume()
    assert newest_frames(tmp_path / "nowhere") == 0
    with pytest.raises(FileNotFoundError, match="no checkpoint"):
        finalize(tmp_path / "nowhere")


def test_the_study_queue_is_the_sweep_files_jobs_seed_by_seed():
    from omegaconf import OmegaConf
    study = evaluate_study.STUDIES["search"]
    jobs = evaluate_study.study_queue(study)
    names = [job.run_dir.name for job in jobs]
    assert names[:4] == ["traj20_robot_seed0", "baseline_seed0", "proximity_seed0", "traj20_robot_stage2_seed0"]
    assert names[-10:] == [f"traj20_robot_stage2_{row}_seed{s}" for row in ("boxes", "dagger") for s in range(3)] + [
        "traj20_seed0"] + [f"baseline_hgps_seed{s}" for s in range(3)]
    assert len(names) == 3 * 4 + 3 + 3 + 1 + 3
    assert jobs[-10].sweep == "study_stage2_boxes" and jobs[-10].needs == ROOT / "results/study/traj20_robot_seed0"
    assert jobs[-1].sweep == "study_hgps" and jobs[-1].needs is None
    dagger = jobs[-7]
    assert dagger.sweep == "study_stage2_dagger" and dagger.needs == ROOT / "results/study/traj20_robot_seed0"
    stage2 = jobs[3]
    assert stage2.needs == ROOT / "results/study/traj20_robot_seed0" and stage2.total_frames == 1_024_000
    assert all(job.run_dir.parent == ROOT / "results/study" for job in jobs)
    for name in study.main:  # a multirun of the sweep goes seed by seed too
        params = OmegaConf.load(ROOT / "sweeps" / f"{name}.yaml").hydra.sweeper.params
        assert list(params).index("seed") < list(params).index("+exp"), name


def test_snapshots_are_weights_only_and_kept_beside_the_rotating_checkpoints(tmp_path):
    t = trainer(tmp_path, frames=256, snapshot_every=128)
    t.train()
    assert [p.name for p in t.checkpoints.all()] == ["ckpt_000000000192.pt", "ckpt_000000000256.pt"]
    assert [p.name for p in t.run_checkpoints.snapshots.all()] == ["ckpt_000000000128.pt", "ckpt_000000000256.pt"]
    snapshot = load_checkpoint(t.run_checkpoints.snapshots.all()[0])
    assert snapshot["frames"] == 128 and "optimizer" not in snapshot
    load_agent(t.run_checkpoints.snapshots.all()[0], "stage1")
    with pytest.raises(ValueError, match=r"snapshot_every=96 is invalid: 0 \(none\) or a multiple of checkpoint_every"):
        trainer(tmp_path / "bad", snapshot_every=96)


def test_the_goals_table_judges_the_issue_bar_from_seed_summaries():

    def seeds(S, SPS):
        return [{"S": a, "SPS": b, "F": a, "ES": b} for a, b in zip(S, SPS)]  # F, ES: the same numbers

    rows = {"SDA S1 (GT traj)": seeds([0.80, 0.70, 0.75], [0.30, 0.28, 0.32]),
            "Baseline": seeds([0.50, 0.52, 0.48], [0.20, 0.18, 0.22]),
            "no adaptation": seeds([0.10, 0.12, 0.11], [0.05, 0.04, 0.06]),
            "SDA S2": seeds([0.65, 0.66, 0.64], [0.20, 0.21, 0.19]),  # S: 0.15 of a 0.25 gap; SPS: none of it
            "SDA S2, one seed": seeds([0.9], [0.3])}
    lines = {tuple(c.strip() for c in line.split("|")[1:3]): line for line in
             evaluate_study.goals_table(rows).splitlines() if line.startswith("| SDA S2")}
    # Welch by hand: S1 - Baseline t = 0.25 / sqrt(0.05²/3 + 0.02²/3) = 8.0 on 2.6 df; S2 - z = 0 t = 66 on 4 df
    assert lines["SDA S2", "S"].endswith("| +0.25 (p 0.0064) | met | 0.60 | met | +0.54 (p 3.1e-07) | met |")
    assert "| 0.00 | not met |" in lines["SDA S2", "SPS"]  # (0.20 - 0.20) / 0.10
    assert lines["SDA S2, one seed", "S"].endswith("| +0.79 (p nan) | n/a |")  # one seed: no test
    assert "Baseline" in evaluate_study.goals_table({"SDA S2": rows["SDA S2"]})  # names what is missing


@pytest.mark.slow
def test_evaluate_study_builds_the_table_from_finished_runs_and_keeps_evaluations(tmp_path, capsys, monkeypatch):
    import dataclasses

    from sda.eval import tables
    monkeypatch.setattr(tables, "IQM_REPS", 200)  # the table's intervals are not what this checks
    study = evaluate_study.STUDIES["search"]

    from sda.eval.runner import read_evaluation
    from sda.train.logs import RunLogger
    from sda.train.stage1 import Stage1Trainer
    from sda.transforms.stack import TransformsConfig
    from tests.stage_runs import MODEL, config, stage2
    baseline = config(model=dataclasses.replace(MODEL, privileged="none"), transforms=TransformsConfig(traj_length=0),
                      snapshot_every=64)
    for name, cfg in {"baseline_seed0": baseline, "traj20_robot_seed0": config(snapshot_every=64)}.items():
        Stage1Trainer(cfg, tmp_path / name, RunLogger(tmp_path / name, name, ["csv"], progress=False)).train()
    stage2(tmp_path, tmp_path / "traj20_robot_seed0", frames=64).train()
    (tmp_path / "stage2").rename(tmp_path / "traj20_robot_stage2_seed0")
    jobs = [evaluate_study.Job("s", name.rsplit("_seed", 1)[0], 0, tmp_path / name, 64, None)
            for name in ("baseline_seed0", "traj20_robot_seed0", "traj20_robot_stage2_seed0")]
    jobs.append(evaluate_study.Job("s", "proximity", 0, tmp_path / "proximity_seed0", 64, None))
    quick = ["env.max_steps=30", "num_envs=2"]
    without_reference = [job for job in jobs if "stage2" not in job.run_dir.name]
    assert evaluate_study.study_table(study, without_reference, tmp_path / "early", episodes=2, overrides=quick) == ""
    early = (tmp_path / "early" / "summary.md").read_text()  # the summary of what is evaluated, before the table
    assert "| Baseline | 1 |" in early and "SDA S2" not in early and not (tmp_path / "early" / "table.md").exists()
    capsys.readouterr()
    table = evaluate_study.study_table(study, jobs, tmp_path, episodes=2, overrides=quick)
    out = capsys.readouterr().out
    assert "Baseline+Proximity: left out, unfinished" in out and out.count("evaluating") == 4
    for row in ("Baseline", "SDA S1 (GT traj)", "no adaptation", "SDA S2"):
        assert row in table
    assert (tmp_path / "table.md").read_text() == table and "The study's goals" in table
    assert not (tmp_path / "heldout.png").exists()  # these runs logged no held-out evaluation: no empty figure
    stage1_means = json.loads((tmp_path / "eval_sda_stage1" / "summary.json").read_text())["per_run"]
    seed0 = next(iter(stage1_means.values()))
    assert f"| SDA S1 (GT traj) | traj20_robot_seed0 | {seed0['S']:.2f} | {seed0['SPS']:.2f} |" in table
    summary = json.loads((tmp_path / "eval_sda_stage2" / "summary.json").read_text())
    assert summary["agent"] == "stage2" and summary["episodes"] == 2
    heldout = tmp_path / "traj20_robot_seed0" / "csv" / "scalars" / "heldout"
    heldout.mkdir(parents=True)
    (heldout / "S.csv").write_text("32,0.25\n64,0.5\n")
    evaluate_study.study_table(study, jobs, tmp_path, episodes=2, overrides=quick)
    assert "evaluating" not in capsys.readouterr().out  # nothing new: the evaluations are kept
    assert (tmp_path / "heldout.png").stat().st_size > 1000  # the curve of the run that logged one
    kept = {p: p.read_bytes() for p in tmp_path.glob("eval_*/*") if p.is_file()}
    for other in ({"episodes": 1, "overrides": quick}, {"episodes": 2, "overrides": ["env.max_steps=20"]}):
        with pytest.raises(SystemExit, match="holds an evaluation with 2 episodes .* pass --replace to replace it"):
            evaluate_study.study_table(study, jobs, tmp_path, **other)  # other settings never replace these ...
    assert {p: p.read_bytes() for p in tmp_path.glob("eval_*/*") if p.is_file()} == kept  # ... nor touch a file

    # a second seed finishes: only it is evaluated, its episodes added to the kept ones
    Stage1Trainer(config(snapshot_every=64, seed=1), tmp_path / "traj20_robot_seed1",
                  RunLogger(tmp_path / "traj20_robot_seed1", "s1", ["csv"], progress=False)).train()
    jobs.append(evaluate_study.Job("s", "traj20_robot", 1, tmp_path / "traj20_robot_seed1", 64, None))
    before = json.loads((tmp_path / "eval_sda_stage1" / "summary.json").read_text())["per_run"]
    table = evaluate_study.study_table(study, jobs, tmp_path, episodes=2, overrides=quick)
    out = capsys.readouterr().out
    seed1 = str(tmp_path / "traj20_robot_seed1")
    assert out.count("evaluating") == 2 and f"SDA S1 (GT traj): evaluating {seed1} on" in out
    merged = json.loads((tmp_path / "eval_sda_stage1" / "summary.json").read_text())
    assert list(merged["per_run"]) == [*before, seed1] and all(merged["per_run"][r] == before[r] for r in before)
    assert len(read_evaluation(tmp_path / "eval_sda_stage1")[0]) == 4  # 2 runs x 2 episodes
    evaluate_study.study_table(study, jobs, tmp_path, episodes=2, redo=True, overrides=quick)
    assert json.loads((tmp_path / "eval_sda_stage1" / "summary.json").read_text()) == merged  # = all at once
    distances = [run["TD"] for run in merged["per_run"].values()]  # the seeds' robots walk apart
    assert merged["std"]["TD"] == pytest.approx(np.std(distances, ddof=1)) and merged["std"]["TD"] > 0
    assert f"{np.mean(distances):.2f} ± {np.std(distances, ddof=1):.2f}" in table.split("SDA S1 (GT traj) |")[1]
    budget = evaluate_study.budget_report(study, tmp_path, episodes=2, overrides=quick, runs=tmp_path)
    assert "### SDA S1 (GT traj) vs Baseline, 64 frames (seed 0)" in budget
    assert "### SDA S1 (GT traj) vs no adaptation, 64 frames (seed 0)" in budget and "| S |" in budget
    assert (tmp_path / "budget" / "traj20_robot_seed0_64_stage1_zero_z" / "episodes.csv").is_file()


def test_only_the_study_settings_write_to_the_committed_results():
    for name, study in evaluate_study.STUDIES.items():
        committed = study.committed
        assert evaluate_study.default_out(name, 100) == committed
        assert evaluate_study.default_out(name, 100, ["threads=1", "num_envs=20", "progress=false"]) == committed
        quick = evaluate_study.default_out(name, 1, ["env.max_steps=20", "threads=1"])
        assert quick.is_relative_to(evaluate_study.ROOT / "outputs") and quick.name.startswith(f"{name}_episodes1_")
        assert evaluate_study.default_out(name, 100, ["env.max_steps=20"]) != committed  # changes the numbers
        assert evaluate_study.default_out(name, 1, ["env.max_steps=20"]) != evaluate_study.default_out(
            name, 1, ["env.max_steps=30"])
        for folder in committed.glob("eval_*"):  # every committed evaluation is recorded as the study's settings
            assert evaluate_study.held_settings(folder) == evaluate_study.settings_of(100), folder
    assert evaluate_study.default_out("habitat", 1) != evaluate_study.default_out("search", 1)


def test_each_study_evaluates_on_its_own_task_and_trains_its_rows():
    """The habitat comparison's jobs are its sweep files' (10.24M frames of stage 1 under
    +recipe=habitat_task, stage 2 on each SDA run) and it evaluates on env=habitat's test split."""
    from hydra import compose, initialize_config_dir

    from sda.config import eval_config, register_configs
    from sda.resources import config_dirs
    register_configs()
    study = evaluate_study.STUDIES["habitat"]
    jobs = evaluate_study.study_queue(study)
    assert [job.run_dir.name for job in jobs[:4]] == ["baseline_seed0", "proximity_seed0", "traj20_robot_seed0",
                                                       "traj20_robot_stage2_seed0"]
    assert len(jobs) == 3 * 4 + 3 and jobs[-1].run_dir.name == "traj20_robot_stage2_boxes_seed2"
    assert {job.total_frames for job in jobs if "stage2" not in job.run_dir.name} == {10_240_000}
    assert jobs[3].needs == ROOT / "results/habitat_main/traj20_robot_seed0"
    for name in study.rows:  # every row's runs come from one of the study's sweeps
        assert any(job.run_dir.name.rsplit("_seed", 1)[0] == evaluate_study.ROWS[name][1] for job in jobs), name
    with initialize_config_dir(str(config_dirs()[0]), version_base=None):
        seen = {name: eval_config(compose("evaluate", [*s.protocol, "episodes=100"]))
                for name, s in evaluate_study.STUDIES.items()}
    assert seen["habitat"].env.split == seen["search"].env.split == "test"
    assert seen["habitat"].env != seen["search"].env and seen["habitat"].num_envs == 10


def test_the_main_comparisons_sweeps_still_compose_what_its_committed_runs_trained_with():
    """A changed default must not change what re-running, resuming or continuing a run of
    the main comparison trains: each of its sweeps, composed today with the row, recipe and
    seed of a committed run, gives the PPO, network and transform settings (and for stage 2
    the adapter's) that run's checkpoint recorded (a new default is pinned where those runs
    trained otherwise)."""
    from hydra import compose, initialize_config_dir
    from omegaconf import OmegaConf

    from sda.checkpoint import Checkpoints
    from sda.config import register_configs, train_config
    from sda.resources import config_dirs
    register_configs()
    jobs = [job for job in evaluate_study.study_queue(evaluate_study.STUDIES["habitat"]) if job.done()]
    assert len(jobs) == 15  # the 9 stage-1 runs and 6 stage-2 runs results/habitat_main holds
    with initialize_config_dir(str(config_dirs()[0]), version_base=None):
        for job in jobs:
            params = OmegaConf.load(config_dirs()[1] / f"{job.sweep}.yaml").hydra.sweeper.params
            cfg = train_config(compose("config", [f"+sweep={job.sweep}", f"+exp={job.exp}",
                                                  f"+recipe={params['+recipe']}", f"seed={job.seed}"]))
            if cfg.stage == 2:  # what the stage-2 trainer builds and records
                cfg = dataclasses.replace(cfg, transforms=cfg.stage2.env_transforms(cfg.transforms))
            now = cfg.to_dict()
            recorded = load_checkpoint(Checkpoints(job.run_dir / "checkpoints").latest())["config"]
            for section in ("algo", "model", "transforms", *(("stage2",) if now["stage"] == 2 else ())):
                changed = {key: (value, now[section].get(key)) for key, value in recorded[section].items()
                           if value != now[section].get(key)}
                assert not changed, f"{job.run_dir.name} {section}: (recorded, composed today) {changed}"


@pytest.mark.slow
def test_a_row_is_evaluated_with_the_sensors_its_runs_were_trained_with(tmp_path):
    """The hGPS Baseline sees three cameras; the test env of its evaluation gets them
    (evaluate.py refuses a checkpoint trained with other sensors)."""
    import dataclasses

    from sda.train.logs import RunLogger
    from sda.train.stage1 import Stage1Trainer
    from sda.transforms.stack import TransformsConfig
    from tests.stage_runs import MODEL, SIM, config
    run = tmp_path / "baseline_hgps_seed0"
    cameras = ["arm", "stereo_left", "stereo_right"]
    cfg = config(model=dataclasses.replace(MODEL, privileged="hgps"), transforms=TransformsConfig(traj_length=0),
                 env=dataclasses.replace(SIM, cameras=cameras))
    Stage1Trainer(cfg, run, RunLogger(run, "h", ["csv"], progress=False)).train()
    from sda.models.loading import trained_sensors
    overrides = trained_sensors(str(run))
    assert overrides[0] == "env.cameras=[arm,stereo_left,stereo_right]"
    assert overrides[1:] == [f"env.{key}={getattr(SIM, key)}" for key in ("depth_width", "depth_height", "hfov_deg",
                                                                            "max_depth")]
    evaluate_study.evaluate(tmp_path / "eval_baseline_hgps", "stage1", [str(run)], 2,
                            ["env.max_steps=30", "num_envs=2"])
    summary = json.loads((tmp_path / "eval_baseline_hgps" / "summary.json").read_text())
    assert list(summary["per_run"]) == [str(run)] and summary["episodes"] == 2


def test_the_readme_results_are_the_summary_the_study_evaluation_writes():
    """Each study's results block in the README is generated (never typed): it equals the
    study's summary.md, which equals the summary of its committed evaluations."""
    from sda.eval.report import seed_means
    from study.readme import block
    for study in evaluate_study.STUDIES.values():
        summary = (study.committed / "summary.md").read_text()
        assert block(*evaluate_study.readme_markers(study)) == summary
        evaluated = {name: study.committed / f"eval_{evaluate_study.ROWS[name][0]}" for name in study.rows}
        per_run = {name: seed_means(folder) for name, folder in evaluated.items() if folder.is_dir()}
        assert per_run and evaluate_study.summary_table(per_run) == summary


def test_a_readme_without_the_block_is_refused_and_left_as_it_was(tmp_path):
    from study.readme import replace_block
    readme = tmp_path / "README.md"
    readme.write_text("# no blocks here\n")
    with pytest.raises(SystemExit, match="has no block <!-- a -->"):
        replace_block("<!-- a -->", "<!-- end -->", "| x |\n", readme)
    readme.write_text("<!-- a -->\nold\n")
    with pytest.raises(SystemExit, match="has no end <!-- end -->"):
        replace_block("<!-- a -->", "<!-- end -->", "| x |\n", readme)
    assert readme.read_text() == "<!-- a -->\nold\n"
    readme.write_text("top\n<!-- a -->\nold\n<!-- end -->\nbottom\n")
    replace_block("<!-- a -->", "<!-- end -->", "| x |\n", readme)
    assert readme.read_text() == "top\n<!-- a -->\n| x |\n<!-- end -->\nbottom\n"
