import numpy as np

from sda.eval.plots import plot_run, read_curve, smooth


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
