"""The report command on hand-made evaluation outputs, and the compute columns on a tiny run."""

import json

import pytest

from sda.eval.compute import evaluations_in_time, latency_ms, parameter_count, training_compute, training_seconds
from sda.eval.report import main, parse_row, report
from sda.eval.tables import welch
from sda.models.loading import load_agent


def evaluation(folder, agent, per_seed):
    folder.mkdir(parents=True)
    per_run = {f"run{i}": values for i, values in enumerate(per_seed)}
    (folder / "summary.json").write_text(json.dumps({"agent": agent, "split": "test", "episodes": 10,
                                                     "per_run": per_run}))
    return folder


def metrics(s):
    return {"S": s, "SPS": s / 2, "F": s / 3, "CR": 0.5, "BYR": 0.1, "TD": 2.0, "FD": 1.5, "ES": s / 2}


def test_the_report_tests_each_row_against_the_reference_and_prints_the_paper(tmp_path, capsys):
    base = evaluation(tmp_path / "base", "stage1", [metrics(0.50), metrics(0.52), metrics(0.48)])
    sda = evaluation(tmp_path / "sda", "stage2", [metrics(0.90), metrics(0.92), metrics(0.89)])
    close = evaluation(tmp_path / "close", "stage2", [metrics(0.40), metrics(0.60), metrics(0.51)])
    text = report({"Baseline": base, "SDA S2": sda, "Other": close}, "Baseline", paper="table1")
    lines = text.splitlines()
    assert lines[2].startswith("| Baseline | 3 | 0.50 ± 0.02 |")
    assert lines[3].startswith("| SDA S2 | 3 | 0.90 ± 0.02* |")  # significant
    assert lines[4].startswith("| Other | 3 | 0.50 ± 0.10 |")  # not significant: no mark
    assert "| SDA S2 (paper) | 0.91 | 0.45 | 0.39 | 0.57 |" in text  # published means: no spread, no count
    published = text.split("The paper's table1 (published means) beside our Baseline:", 1)[1]
    assert "| Baseline (ours) | 0.50 ± 0.02 |" in published  # ours, named apart from the paper's rows
    main([f"Baseline={base}", f"SDA S2={sda}", "--reference", "Baseline", "--format", "latex"])
    assert r"\begin{tabular}" in capsys.readouterr().out
    main([f"Baseline={base}", f"Other={close}", "--reference", "Baseline", "--p-values"])
    p_values = capsys.readouterr().out.split("| method | S |", 1)[1].splitlines()
    expected = welch([0.40, 0.60, 0.51], [0.50, 0.52, 0.48])[1]  # S of Other against Baseline
    assert p_values[2].startswith(f"| Other | {expected:.2g} |") and expected > 0.05
    with pytest.raises(FileNotFoundError, match="summary.json does not exist"):
        parse_row(f"X={tmp_path / 'nothing'}")
    with pytest.raises(ValueError, match="NAME=EVAL_DIR"):
        parse_row(str(base))
    with pytest.raises(SystemExit):
        main([f"Baseline={base}", "--reference", "SDA"])


def test_compute_columns_of_a_tiny_trained_run(stage1_run):
    weights = load_agent(stage1_run, "stage1").stage1.modules.parameters()
    assert parameter_count("stage1", stage1_run) == sum(p.numel() for p in weights)
    median, p95 = latency_ms("stage1", stage1_run, steps=120)
    assert 0 < median <= p95
    c = training_compute(stage1_run)
    assert c["frames"] == 64 and c["train_hours"] > 0 and c["machine"] == "not recorded"
    assert latency_ms("heuristic", "0", steps=60)[0] > 0


def test_evaluations_are_timed_by_the_training_batches_before_them(tmp_path):
    """Batches of 100 frames at 100, 50 and 200 frames/s end at 1, 3 and 3.5 s of training;
    an evaluation at frame 200 counts the first two batches, one past the log none."""
    scalars = tmp_path / "csv" / "scalars"
    (scalars / "time").mkdir(parents=True)
    (scalars / "heldout").mkdir()
    (scalars / "time" / "frames_per_s.csv").write_text("100,100\n200,50\n300,200\n")
    (scalars / "heldout" / "S.csv").write_text("100,0.25\n200,0.5\n400,0.75\n")
    assert training_seconds(tmp_path)[1].tolist() == [1.0, 3.0, 3.5]
    seconds, values = evaluations_in_time(tmp_path, "heldout/S")
    assert seconds.tolist() == [1.0, 3.0, float("inf")] and values.tolist() == [0.25, 0.5, 0.75]


def write_episodes(folder, values_by_metric: dict, run="r", scenes=None):
    """An evaluation of one run whose episodes hold the given values (others 0), played in
    the apartments ``scenes`` (no scene_index column without them, as older evaluations)."""
    import csv

    from sda.eval.paired import PAIRED_METRICS
    folder.mkdir(parents=True)
    n = len(next(iter(values_by_metric.values())))
    place = ["scene_index"] if scenes else []
    with open(folder / "episodes.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=["run", "episode_id", *PAIRED_METRICS, *place])
        writer.writeheader()
        for i in range(n):
            writer.writerow({"run": run, "episode_id": float(i),
                             **{k: values_by_metric.get(k, [0.0] * n)[i] for k in PAIRED_METRICS},
                             **({"scene_index": scenes[i]} if scenes else {})})
    (folder / "summary.json").write_text("{}")


def test_the_paired_test_refuses_episodes_played_in_other_apartments(tmp_path):
    """Episode ids 0-2 of the test split and of the training apartments are different
    episodes: pairing them would test noise. The same apartments pair as before."""
    from sda.eval.paired import paired_rows, read_episodes
    write_episodes(tmp_path / "test", {"S": [1, 0, 1]}, scenes=[35, 65, 12])
    write_episodes(tmp_path / "seen", {"S": [0, 0, 1]}, scenes=[8, 12, 3])
    write_episodes(tmp_path / "again", {"S": [0, 1, 1]}, scenes=[35, 65, 12])
    with pytest.raises(ValueError, match="episode 0 \\(and 2 more\\) is played in different apartments"):
        paired_rows(read_episodes(tmp_path / "test"), read_episodes(tmp_path / "seen"))
    assert {r["metric"]: r for r in paired_rows(read_episodes(tmp_path / "test"),
                                                read_episodes(tmp_path / "again"))}["S"]["n"] == 3


def test_the_paired_test_matches_episodes_and_drops_undefined_pairs(tmp_path, capsys):
    from sda.eval.paired import main as paired_main
    from sda.eval.paired import paired_rows, read_episodes
    nan = float("nan")
    # S: A finds in every episode, B in none of the first four: difference 0.8, paired p 0.016
    write_episodes(tmp_path / "a", {"S": [1, 1, 1, 1, 1], "FD": [1.5, 1.6, nan, 1.4, 1.5],
                                    "SPS": [0.5, 0.4, 0.6, 0.5, 0.5]})
    write_episodes(tmp_path / "b", {"S": [0, 0, 0, 0, 1], "FD": [2.5, nan, 2.0, 2.4, 2.5],
                                    "SPS": [0.5, 0.4, 0.6, 0.5, 0.5]})
    rows = {r["metric"]: r for r in paired_rows(read_episodes(tmp_path / "a"), read_episodes(tmp_path / "b"))}
    assert rows["S"]["diff"] == pytest.approx(0.8) and rows["S"]["p"] < 0.05 and rows["S"]["n"] == 5
    assert rows["FD"]["n"] == 3 and rows["FD"]["diff"] == pytest.approx(1.5 - 2.5, abs=0.05)  # episodes 0, 3, 4
    assert rows["SPS"]["diff"] == 0 and rows["SPS"]["p"] == 1.0  # identical episodes: nothing to test
    assert rows["FD"]["p"] == 0.0  # the same difference in every pair: t is infinite
    assert rows["ES"]["n"] == 5 and rows["ES"]["p"] == 1.0
    paired_main([f"A={tmp_path / 'a'}", f"B={tmp_path / 'b'}"])
    assert "| S | 1.000 | 0.200 | +0.800 |" in capsys.readouterr().out
    write_episodes(tmp_path / "two", {"S": [1, 0]}, run="x")
    with open(tmp_path / "two" / "episodes.csv", "a") as f:
        f.write("y,0.0," + ",".join(["0"] * 9) + "\n")
    with pytest.raises(ValueError, match="holds 2 runs"):
        read_episodes(tmp_path / "two")
    # naming a run picks its episodes out of an evaluation of several (the study's, one per row)
    assert read_episodes(tmp_path / "two", "y")[0]["S"] == 0.0
    assert [e["S"] for e in read_episodes(tmp_path / "two", "x").values()] == [1.0, 0.0]
    with pytest.raises(ValueError, match="holds no run 'z'"):
        read_episodes(tmp_path / "two", "z")
    paired_main([f"A={tmp_path / 'two'}", f"B={tmp_path / 'a'}", "--run-a", "x"])
    assert "| S | 0.500 | 1.000 | -0.500 |" in capsys.readouterr().out


def test_the_interquartile_mean_and_its_interval_over_seeds_on_hand_made_scores():
    """IQM (rliable): the mean of the middle half of every seed's episode scores, here of
    1..16 the mean of 5..12; seeds that agree leave nothing to resample (a zero-width
    interval), seeds that differ give an interval around the estimate."""
    import numpy as np

    from sda.eval.tables import iqm_interval, iqm_table
    scores = np.arange(1.0, 17.0).reshape(4, 4)
    estimate, low, high = iqm_interval(scores)
    assert estimate == pytest.approx(8.5) and low < estimate < high
    same = np.tile([0.0, 1.0, 1.0, 0.5], (3, 1))
    assert iqm_interval(same) == pytest.approx((0.75, 0.75, 0.75))
    assert iqm_interval(scores) == iqm_interval(scores)  # seeded: the same table every time
    table = iqm_table({"two": {"S": scores[:2]}, "one": {"S": scores[:1]}}, ["S"])
    assert "| one | 1 | n/a |" in table and table.splitlines()[2].startswith("| two | 2 | ")


def test_the_report_adds_the_iqm_of_each_row_from_its_episodes(tmp_path, capsys):
    from sda.eval.paired import PAIRED_METRICS
    from sda.eval.runner import write_evaluation
    folders = {}
    for name, s_by_seed in (("Baseline", [[0, 0, 1, 1], [0, 1, 1, 1]]), ("SDA", [[1, 1, 1, 1], [1, 1, 1, 1]])):
        rows = [{"run": f"{name}_seed{seed}", "episode_id": float(i)} | dict.fromkeys(PAIRED_METRICS, 0.5) | {"S": s}
                for seed, values in enumerate(s_by_seed) for i, s in enumerate(values)]
        folders[name] = tmp_path / name
        folders[name].mkdir()
        per_run = {f"{name}_seed{seed}": dict.fromkeys(PAIRED_METRICS, 0.5) for seed in range(2)}
        write_evaluation(folders[name], rows, {"agent": "stage1", "split": "test", "episodes": 4, "per_run": per_run})
    main([f"{n}={f}" for n, f in folders.items()] + ["--reference", "Baseline", "--iqm"])
    out = capsys.readouterr().out
    assert "| SDA | 2 | 1.00 [1.00, 1.00] | 0.50 [0.50, 0.50] |" in out  # every episode S 1, SPS 0.5
    assert "stratified-bootstrap interval over training seeds" in out
