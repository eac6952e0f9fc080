"""Result tables in the paper's layout, in Markdown or LaTeX.

``metrics_table``: one row per run, ``mean ± std`` over the run's episodes.
``comparison_table``: one row per method, ``mean ± std`` over *training seeds* (each seed
contributes its mean over episodes), with Welch's t-test (scipy, unequal variances)
between a reference row and every other row, as the paper's significance appendix does:
a cell whose difference to the reference is significant at ``alpha`` is marked ``*``
(``^{*}`` in LaTeX).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy import stats

TABLE_METRICS = ("S", "SPS", "F", "CR", "BYR", "TD", "FD", "ES")


def _finite(values) -> np.ndarray:
    v = np.asarray(values, dtype=np.float64)
    return v[~np.isnan(v)]


def metrics_table(runs: dict[str, list[dict]]) -> str:
    """One row per run; each cell ``mean ± std`` over the run's episodes (NaNs skipped)."""
    lines = ["| run | " + " | ".join(TABLE_METRICS) + " |",
             "|---|" + "---|" * len(TABLE_METRICS)]
    for name, rows in runs.items():
        cells = []
        for k in TABLE_METRICS:
            v = _finite([r[k] for r in rows])
            cells.append(f"{v.mean():.2f} ± {v.std():.2f}" if len(v) else "n/a")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def welch(a, b) -> tuple[float, float]:
    """Welch's t statistic and two-sided p-value of mean(a) - mean(b)."""
    result = stats.ttest_ind(_finite(a), _finite(b), equal_var=False)
    return float(result.statistic), float(result.pvalue)


def seed_p_value(seeds: list[dict], reference: list[dict], metric: str) -> float | None:
    """Welch's p of ``metric`` over two rows' per-seed means; None where either row has
    fewer than two finite values (no spread to test)."""
    a, b = _finite([s[metric] for s in seeds]), _finite([s[metric] for s in reference])
    return welch(a, b)[1] if len(a) > 1 and len(b) > 1 else None


def p_value_table(methods: dict[str, list[dict]], reference: str, metrics=TABLE_METRICS) -> str:
    """Welch's two-sided p-value of every row against ``reference``, per metric, over the
    rows' per-seed means (Markdown): the numbers behind ``comparison_table``'s marks. A row
    or reference with fewer than two seeds has no spread to test ("n/a")."""
    ref = methods[reference]
    lines = ["| method | " + " | ".join(metrics) + " |", "|---|" + "---|" * len(metrics)]
    for name, seeds in methods.items():
        if name == reference:
            continue
        cells = [("n/a" if p is None else f"{p:.2g}") for p in (seed_p_value(seeds, ref, k) for k in metrics)]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + f"\n\n(Welch's t-test against {reference} over training seeds, two-sided p)"


def _seeds_cell(values: np.ndarray) -> str:
    if not len(values):
        return "n/a"
    return f"{values.mean():.2f} ± {values.std(ddof=1):.2f}" if len(values) > 1 else f"{values.mean():.2f}"


def comparison_table(methods: dict[str, list[dict]], reference: str, metrics=TABLE_METRICS, alpha: float = 0.05,
                     fmt: str = "markdown", seed_counts: bool = True) -> str:
    """``methods[name]`` is one summary dict per training seed (metric -> mean over episodes).
    A cell is ``mean ± std`` over the seeds, or the mean alone for one seed (no spread to
    show); ``seed_counts`` adds a column with each row's number of seeds."""
    if reference not in methods:
        raise ValueError(f"reference row {reference!r} is not among the methods {sorted(methods)}")
    if fmt not in ("markdown", "latex"):
        raise ValueError(f"table format {fmt!r} is unknown; expected 'markdown' or 'latex'")
    ref = methods[reference]
    rows = []
    for name, seeds in methods.items():
        cells = [str(len(seeds))] if seed_counts else []
        for k in metrics:
            cell = _seeds_cell(_finite([s[k] for s in seeds]))
            p = None if name == reference else seed_p_value(seeds, ref, k)
            if p is not None and p < alpha:
                cell += "*" if fmt == "markdown" else "^{*}"
            cells.append(cell)
        rows.append((name, cells))
    columns = (["seeds"] if seed_counts else []) + list(metrics)
    if fmt == "markdown":
        lines = ["| method | " + " | ".join(columns) + " |", "|---|" + "---|" * len(columns)]
        lines += [f"| {name} | " + " | ".join(cells) + " |" for name, cells in rows]
        lines.append(f"\n(mean ± std over training seeds, the mean alone for one seed; * Welch's t-test against "
                     f"{reference}, p < {alpha})")
        return "\n".join(lines)
    lines = [r"\begin{tabular}{l" + "c" * len(columns) + "}", r"\hline",
             "Method & " + " & ".join("seeds" if c == "seeds" else f"${c}$" for c in columns) + r" \\", r"\hline"]
    for name, cells in rows:
        lines.append(name + " & " + " & ".join("$" + c.replace("±", r"\pm") + "$" for c in cells) + r" \\")
    lines += [r"\hline", r"\end{tabular}"]
    return "\n".join(lines)


IQM_REPS = 10_000  # bootstrap resamples: the CI's ends move by about 0.01 between seeds of the resampling


def iqm_interval(scores: np.ndarray, reps: int | None = None, seed: int = 0) -> tuple[float, float, float]:
    """The interquartile mean of a (training seeds, episodes) score matrix and its 95 %
    stratified-bootstrap confidence interval (rliable, Agarwal et al. 2021): each episode
    is a task whose seeds are resampled with replacement, so the interval says how much
    the IQM moves with the training seeds. Seeded: the same scores give the same interval."""
    try:
        from rliable import library, metrics  # imports arch and statsmodels: only when asked
    except ImportError as err:
        raise ImportError(f"interquartile means need rliable ({err}): pip install 'sda[stats]'") from None

    # rliable 1.2's StratifiedBootstrap draws its indices from numpy's global RNG whatever
    # random_state says (library.py, update_indices): seed that, and give the caller's back
    reps = reps or IQM_REPS
    caller = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=".*random_state.*deprecated")  # arch 7, through rliable
            estimate, interval = library.get_interval_estimates(
                {"row": np.asarray(scores, dtype=np.float64)}, lambda x: np.array([metrics.aggregate_iqm(x)]),
                reps=reps, random_state=np.random.RandomState(seed))
    finally:
        np.random.set_state(caller)
    return float(estimate["row"][0]), float(interval["row"][0, 0]), float(interval["row"][1, 0])


def iqm_table(scores: dict[str, dict[str, np.ndarray]], metrics) -> str:
    """``scores[row][metric]`` a (seeds, episodes) matrix -> Markdown: each cell the IQM
    and its 95 % stratified-bootstrap interval over seeds ("n/a" for one seed: no seeds to
    resample). The episodes are rliable's tasks: the IQM is robust to a few odd episodes,
    and for a metric that is 0 in more than three quarters of them it is 0 whatever the rest."""
    lines = ["| method | seeds | " + " | ".join(metrics) + " |", "|---|---|" + "---|" * len(metrics)]
    for name, by_metric in scores.items():
        seeds = len(next(iter(by_metric.values())))
        cells = []
        for k in metrics:
            if seeds < 2:
                cells.append("n/a")
                continue
            estimate, low, high = iqm_interval(by_metric[k])
            cells.append(f"{estimate:.2f} [{low:.2f}, {high:.2f}]")
        lines.append(f"| {name} | {seeds} | " + " | ".join(cells) + " |")
    note = (f"(interquartile mean of every seed's per-episode values, the episodes as rliable's tasks; 95 % "
            f"stratified-bootstrap interval over training seeds, {IQM_REPS:,} resamples. It leaves out the lowest "
            "and highest quarter of the episodes: for a metric that is 0 or 1 per episode (S, CR) or 0 in most "
            "(ES), read it beside the means)")
    return "\n".join(lines) + "\n\n" + note
