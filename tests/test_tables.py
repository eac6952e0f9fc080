import math

import numpy as np
import pytest
from scipy import stats

from sda.eval.tables import comparison_table, metrics_table, p_value_table, welch


def test_welch_matches_the_formula():
    a, b = np.array([0.9, 0.8, 0.85, 0.95]), np.array([0.5, 0.7, 0.6])
    t, p = welch(a, b)
    se = math.sqrt(a.var(ddof=1) / 4 + b.var(ddof=1) / 3)
    assert t == pytest.approx((a.mean() - b.mean()) / se)
    # Welch-Satterthwaite degrees of freedom, then the two-sided p of that t.
    va, vb = a.var(ddof=1) / 4, b.var(ddof=1) / 3
    dof = (va + vb) ** 2 / (va**2 / 3 + vb**2 / 2)
    from scipy import stats
    assert p == pytest.approx(2 * stats.t.sf(abs(t), dof))


def seeds(values, key="S"):
    return [{key: v} for v in values]


def test_comparison_table_marks_only_significant_rows():
    methods = {"Baseline": seeds([0.50, 0.52, 0.48]), "SDA": seeds([0.80, 0.82, 0.79]),
               "Noisy": seeds([0.40, 0.60, 0.51])}
    md = comparison_table(methods, "Baseline", metrics=("S",))
    lines = md.splitlines()
    assert lines[0] == "| method | seeds | S |"
    assert lines[2] == "| Baseline | 3 | 0.50 ± 0.02 |"
    assert lines[3] == "| SDA | 3 | 0.80 ± 0.02* |"
    assert lines[4] == "| Noisy | 3 | 0.50 ± 0.10 |"  # same mean, no mark
    tex = comparison_table(methods, "Baseline", metrics=("S",), fmt="latex")
    assert r"SDA & $3$ & $0.80 \pm 0.02^{*}$ \\" in tex and tex.startswith(r"\begin{tabular}{lcc}")
    # one seed: its mean alone (no spread to show, no test), and no seeds column when asked
    single = comparison_table({"Baseline": seeds([0.5, 0.52]), "New": seeds([0.9])}, "Baseline", metrics=("S",),
                              seed_counts=False).splitlines()
    assert single[0] == "| method | S |" and single[3] == "| New | 0.90 |"


def test_p_value_table_gives_welch_p_per_row_and_n_a_for_one_seed():
    """Each row's p is Welch's test of its seeds' means against the reference's."""
    methods = {"Baseline": seeds([0.50, 0.52, 0.48]), "SDA": seeds([0.80, 0.82, 0.79]), "New": seeds([0.9])}
    lines = p_value_table(methods, "Baseline", metrics=("S",)).splitlines()
    expected = stats.ttest_ind([0.80, 0.82, 0.79], [0.50, 0.52, 0.48], equal_var=False).pvalue
    assert lines[0] == "| method | S |"
    assert lines[2] == f"| SDA | {expected:.2g} |" and expected < 1e-4
    assert lines[3] == "| New | n/a |"  # one seed: no spread to test
    assert not any(line.startswith("| Baseline |") for line in lines)


def test_comparison_table_errors():
    with pytest.raises(ValueError, match="reference row"):
        comparison_table({"A": seeds([1, 2])}, "B", metrics=("S",))
    with pytest.raises(ValueError, match="format"):
        comparison_table({"A": seeds([1, 2])}, "A", metrics=("S",), fmt="html")


def test_metrics_table_skips_nan():
    rows = [{k: 1.0 for k in ("S", "SPS", "F", "CR", "BYR", "TD", "ES")} | {"FD": math.nan},
            {k: 0.0 for k in ("S", "SPS", "F", "CR", "BYR", "TD", "ES")} | {"FD": 2.0}]
    line = metrics_table({"x": rows}).splitlines()[2]
    assert line.startswith("| x | 0.50 ± 0.50 |") and "| 2.00 ± 0.00 |" in line


def hand_made_evaluation(folder, s_values, es_values):
    """An evaluation whose episodes have the given S and ES (every other metric 0.5)."""
    from sda.eval.paired import PAIRED_METRICS
    from sda.eval.runner import write_evaluation
    folder.mkdir(parents=True)
    rows = [{"run": "r", "episode_id": float(i)} | dict.fromkeys(PAIRED_METRICS, 0.5) | {"S": s, "ES": es}
            for i, (s, es) in enumerate(zip(s_values, es_values))]
    write_evaluation(folder, rows, {"mean": {}})


def test_paper_tables_put_ours_beside_the_paper_and_test_each_row_against_the_reference(tmp_path):
    from study import paper_tables
    table = paper_tables.TABLES["traj_length"]
    by_label = {r.label: r for r in table.rows}
    hand_made_evaluation(tmp_path / by_label["20 (MLP)"].evaluation, [1, 1, 1, 1, 0, 1], [1, 0, 1, 0, 1, 0])
    hand_made_evaluation(tmp_path / by_label["1"].evaluation, [0, 0, 0, 0, 0, 0], [1, 0, 1, 0, 1, 0])
    run = tmp_path / by_label["1"].run  # its run: 90 s from the log's first line to its last checkpoint
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "ckpt_000001024000.pt").touch()
    (run / "run_info.json").write_text('{"machine": "Some CPU, 2 cores", "threads": 1}')
    (run / "train.log").write_text("[2026-01-01 10:00:00,000][x][INFO] - starting fresh\n"
                                   "[2026-01-01 10:01:30,000][x][INFO] - checkpoint r/ckpt_000001024000.pt\n"
                                   "[2026-01-01 10:05:00,000][x][INFO] - done\n")
    text = paper_tables.render(table, tmp_path)
    assert "* 1: `results/tables/runs/traj1_robot_seed0`, 1,024,000 frames in 2 min on Some CPU, 2 cores, 1 thread(s)" \
        in text
    assert "| 1 | 0.00 (0.55) | 0.50 (0.14) |" in text  # ours (the paper's)
    assert "| 20 (MLP) | 0.83 (0.92) |" in text
    assert "| 5 | – (0.62) |" in text and "| 5 | not run yet |" in text
    # S: 0 - 5/6 in every episode but one: paired p tiny, the paper's direction (0.55 < 0.92);
    # ES: the same episodes: no difference, p = 1
    line = next(r for r in text.splitlines() if r.startswith("| 1 | -0.83"))
    assert "(paper -0.37)" in line and "the paper's direction" in line.split("|")[2]
    assert "+0.00 (paper -0.47), p 1: not significant" in line
    written = paper_tables.write(tmp_path)
    assert [p.name for p in written] == [f"{name}.md" for name in paper_tables.TABLES]
    assert written[0].read_text() == text


def test_the_committed_paper_tables_are_what_the_command_writes(tmp_path):
    from study import paper_tables
    base = paper_tables.root()
    for path in paper_tables.write(base, tmp_path):
        assert path.read_text() == (base / "results" / "tables" / path.name).read_text(), path.name


def test_the_budget_table_evaluates_snapshots_of_a_run_still_training(tmp_path, monkeypatch):
    from study import paper_tables
    table = paper_tables.TABLES["budget"]
    by_label = {r.label: r for r in table.rows}
    assert [r.label for r in table.rows[:2]] == ["Baseline, 1.024M", "SDA S1, 1.024M"]
    assert by_label["SDA S1, 5.120M"].evaluation == "results/study/budget/traj20_robot_seed0_5120000_stage1"
    later = by_label["SDA S1, 6.144M"]  # the study's run at 5.12M + the continuation's first snapshot
    assert later.versus == "Baseline, 6.144M" and later.snapshot == 1_024_000
    assert later.checkpoint == ("results/tables/runs/traj20_robot_budget_seed0/checkpoints/snapshots/"
                                "ckpt_000001024000.pt")
    assert by_label["SDA S1 with z = 0, 10.240M"].agent == "stage1_zero_z"
    assert by_label["SDA S1 with z = 0, 10.240M"].versus == "SDA S1, 10.240M"
    # the continuation has reached its first snapshot: that row can be evaluated, the next cannot yet
    run = tmp_path / later.run
    (run / "checkpoints" / "snapshots").mkdir(parents=True)
    (run / "checkpoints" / "ckpt_000001024000.pt").touch()
    assert paper_tables.row_status(later, table, tmp_path) == "trained, not evaluated"
    assert paper_tables.row_status(by_label["SDA S1, 7.168M"], table, tmp_path) == \
        "training, 1,024,000 of 2,048,000 frames"
    # evaluating a snapshot loads that file and never finalizes the run (it is still training)
    calls = []
    monkeypatch.setattr(paper_tables, "finalize", lambda run: pytest.fail("finalized a run still training"))
    monkeypatch.setattr(paper_tables, "trained_sensors", lambda path: calls.append(("sensors", path)) or [])
    monkeypatch.setattr(paper_tables, "evaluate_with",
                        lambda cmd, out, runs_from: calls.append((cmd, out, runs_from)))
    paper_tables.evaluate_row(later, tmp_path)
    assert calls[0] == ("sensors", tmp_path / later.checkpoint)
    assert f"checkpoints=[{later.checkpoint}]" in calls[1][0]  # named from the checkout, found under it
    assert calls[1][1:] == (tmp_path / later.evaluation, tmp_path)
    # a run evaluated at two snapshots is listed once among the runs trained for the table
    for label in ("SDA S1, 6.144M", "SDA S1, 7.168M", "Baseline, 6.144M"):
        hand_made_evaluation(tmp_path / by_label[label].evaluation, [1, 0, 1], [0, 0, 1])
    (run / "run_info.json").write_text('{"machine": "Some CPU, 2 cores", "threads": 1}')
    (run / "train.log").write_text("[2026-01-01 10:00:00,000][x][INFO] - starting fresh\n"
                                   "[2026-01-01 10:10:00,000][x][INFO] - checkpoint r/ckpt_000002048000.pt\n")
    (run / "checkpoints" / "ckpt_000002048000.pt").touch()
    baseline = tmp_path / by_label["Baseline, 6.144M"].run
    baseline.mkdir(parents=True)
    (baseline / "run_info.json").write_text((run / "run_info.json").read_text())
    (baseline / "train.log").write_text((run / "train.log").read_text())
    text = paper_tables.render(table, tmp_path)
    assert text.count("`results/tables/runs/traj20_robot_budget_seed0`") == 1
    assert "| SDA S1, 6.144M vs Baseline, 6.144M | +0.00, p 1: not significant |" in text
    assert "stage 1 for the frames its label gives" in text


def test_the_scene_table_evaluates_in_the_training_apartments_and_on_the_test_split(tmp_path, monkeypatch):
    from study import paper_tables
    table = paper_tables.TABLES["scenes"]
    by_label = {r.label: r for r in table.rows}
    seen = by_label["z = 0, 20 apartments, in them"]
    assert seen.run == "results/tables/runs/traj20_scenes20_seed0" and seen.agent == "stage1_zero_z"
    assert seen.versus == "SDA S1 (world frame), 20 apartments, in them"
    assert seen.evaluation.endswith("_5120000_seen_zero_z")
    test = by_label["Baseline, 20 apartments, test split"]
    assert test.overrides == () and test.evaluation.endswith("baseline_scenes20_seed0_5120000_test")
    # "in them": the evaluation's split and scene count come after the default test split, so they win
    calls = []
    monkeypatch.setattr(paper_tables, "load_checkpoint", lambda path: {"finalized": True})
    monkeypatch.setattr(paper_tables, "trained_sensors", lambda path: [])
    monkeypatch.setattr(paper_tables, "evaluate_with", lambda cmd, out, runs_from: calls.append(cmd))
    paper_tables.evaluate_row(seen, tmp_path)
    command = calls[0]
    assert command.index("+protocol=study") < command.index("env.split=train")
    assert command[-2:] == ["env.split=train", "env.num_scenes=20"] and "agent=stage1_zero_z" in command


def test_a_run_s_wall_time_leaves_out_the_pause_between_a_stop_and_its_resume(tmp_path):
    """10 min to a SIGTERM checkpoint (the 2 min after the last regular one count: that
    checkpoint kept them), a 2-hour pause, then 30 min after the resume: 40 min of wall time."""
    from study import paper_tables
    run = tmp_path / "run"
    (run / "checkpoints").mkdir(parents=True)
    (run / "checkpoints" / "ckpt_000002048000.pt").touch()
    (run / "run_info.json").write_text('{"machine": "Some CPU, 2 cores", "threads": 1}')
    (run / "train.log").write_text(
        "[2026-01-01 10:00:00,000][x][INFO] - resume=auto: no checkpoint yet, starting fresh\n"
        "[2026-01-01 10:08:00,000][x][INFO] - checkpoint r/ckpt_000001024000.pt\n"
        "[2026-01-01 10:10:00,000][x][WARNING] - SIGTERM: checkpoint r/ckpt_000001100000.pt written; stopping\n"
        "[2026-01-01 10:10:01,000][x][WARNING] - SIGTERM: stopped at a batch boundary\n"
        "[2026-01-01 12:10:00,000][x][INFO] - resume=auto: continuing from r/ckpt_000001100000.pt\n"
        "[2026-01-01 12:10:00,500][x][INFO] - resumed from r/ckpt_000001100000.pt at 1100000 frames\n"
        "[2026-01-01 12:40:00,500][x][INFO] - checkpoint r/ckpt_000002048000.pt\n"
        "[2026-01-01 12:45:00,000][x][INFO] - held-out evaluation at 2048000 frames: S 0.5\n")
    assert paper_tables.run_record(run) == "2,048,000 frames in 40 min on Some CPU, 2 cores, 1 thread(s)"


def test_the_study_s_evaluation_protocol_is_one_preset():
    """``+protocol=study`` (conf/protocol/study.yaml) is the study's test episodes of
    env=search, 10 sub-envs at once, as every committed evaluation was made; a row's own
    overrides after it win."""
    from hydra import compose, initialize_config_dir

    from sda.config import eval_config, register_configs
    from sda.eval.runner import STUDY_PROTOCOL
    from sda.resources import config_dirs, env_preset
    from sda.sim.config import make_config
    register_configs()
    with initialize_config_dir(str(config_dirs()[0]), version_base=None):
        study = eval_config(compose("evaluate", [*STUDY_PROTOCOL, "episodes=100"]))
        seen = eval_config(compose("evaluate", [*STUDY_PROTOCOL, "env.split=train"]))
    assert study.env == make_config(**{**env_preset("search"), "split": "test"})
    assert (study.num_envs, study.progress, study.episodes) == (10, False, 100)
    assert seen.env.split == "train"
