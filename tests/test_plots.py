import numpy as np

from sda.eval.plots import compare_figure, main, plot_run, read_curve, smooth


def test_smooth_is_a_trailing_mean():
    np.testing.assert_allclose(smooth(np.array([1.0, 3.0, 5.0, 7.0]), 2), [1.0, 2.0, 4.0, 6.0])


def test_plot_run_reads_csv_logs(tmp_path):
    scalars = tmp_path / "csv" / "scalars" / "episode"
    scalars.mkdir(parents=True)
    (scalars / "S.csv").write_text("100,0.5\n200,0.75\n")
    x, y = read_curve(tmp_path, "episode/S")
    assert x.tolist() == [100, 200] and y.tolist() == [0.5, 0.75]
    out = plot_run(tmp_path, tmp_path / "curves.png")
    assert out.stat().st_size > 1000


def test_compare_draws_several_runs(tmp_path):
    for name, shift in (("a", 0.0), ("b", 1.0)):
        scalars = tmp_path / name / "csv" / "scalars" / "episode"
        scalars.mkdir(parents=True)
        (scalars / "first_encounter_step.csv").write_text(f"100,{400 + shift}\n200,{300 + shift}\n")
        (scalars / "FD.csv").write_text(f"100,{2.5 + shift}\n200,{2.0 + shift}\n")
    main([str(tmp_path / "a"), str(tmp_path / "b"), "--compare", "--out", str(tmp_path / "c.png")])
    assert (tmp_path / "c.png").stat().st_size > 1000


def test_compare_draws_the_named_curves_unsmoothed_when_they_are_few(tmp_path):
    """Held-out curves (one point per eval_every) are drawn as logged, one panel each."""
    for name, values in (("a", (0.1, 0.3)), ("b", (0.2, 0.6))):
        scalars = tmp_path / name / "csv" / "scalars" / "heldout"
        scalars.mkdir(parents=True)
        (scalars / "F.csv").write_text(f"1024000,{values[0]}\n2048000,{values[1]}\n")
        (scalars / "ES.csv").write_text(f"1024000,{values[1]}\n2048000,{values[0]}\n")
    fig = compare_figure([tmp_path / "a", tmp_path / "b"], panels=[("heldout/F", "F"), ("heldout/ES", "ES")])
    f_panel, es_panel = fig.axes
    assert f_panel.get_title() == "F" and es_panel.get_title() == "ES"
    assert [line.get_label() for line in f_panel.lines] == ["a", "b"]
    assert f_panel.lines[1].get_ydata().tolist() == [0.2, 0.6] and es_panel.lines[0].get_ydata().tolist() == [0.3, 0.1]
    runs = [str(tmp_path / "a"), str(tmp_path / "b")]
    main([*runs, "--compare", "--panels", "heldout/F", "--out", str(tmp_path / "h.png")])
    assert (tmp_path / "h.png").stat().st_size > 1000
