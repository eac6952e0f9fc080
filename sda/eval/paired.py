"""Two evaluations of the same episodes compared episode by episode: a paired t-test per
metric (scipy's ``ttest_rel``). This is the test for one training seed of each agent (a
diagnosis, or a budget-by-budget look at a study run); claims about methods need several
seeds and Welch's t-test over them (``sda.eval.report``).

    python -m sda.eval.paired "traj20_robot 1M=EVAL_A" "baseline 1M=EVAL_B"

    python -m sda.eval.paired "boxes=EVAL_BOXES" "dagger=EVAL_DAGGER" \
        --run-a RUNS/traj20_robot_stage2_boxes_seed1 --run-b RUNS/traj20_robot_stage2_dagger_seed1

Episodes are matched by ``episode_id``, and refused where the same id was played in
another apartment (``scene_index``: evaluations of different splits). An evaluation of
several runs (the study's, one per row) needs ``--run-a``/``--run-b`` to say which run's
episodes to compare. A metric that is undefined in an episode (FD when the humanoid was
never found) drops that pair.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from scipy import stats

from sda.eval.report import parse_row
from sda.eval.runner import read_episode_rows
from sda.eval.tables import TABLE_METRICS

PAIRED_METRICS = (*TABLE_METRICS, "first_encounter_step")


def read_episodes(folder: Path, run: str | None = None) -> dict[int, dict]:
    """episode id -> its metrics, from an evaluation of one run, or of ``run`` (the run
    column's value, as the evaluation's ``checkpoints`` named it) among several."""
    rows = read_episode_rows(folder)
    runs = {r["run"] for r in rows}
    if run is not None:
        if run not in runs:
            raise ValueError(f"{folder} holds no run {run!r}; it holds {sorted(runs)}")
        rows = [r for r in rows if r["run"] == run]
    elif len(runs) != 1:
        raise ValueError(f"{folder} holds {len(runs)} runs ({sorted(runs)}); name the one to compare "
                         "(--run-a / --run-b)")
    place = ("scene_index",) if rows and "scene_index" in rows[0] else ()  # older evaluations lack it
    return {int(r["episode_id"]): {k: float(r[k]) for k in (*PAIRED_METRICS, *place)} for r in rows}


def paired_rows(a: dict[int, dict], b: dict[int, dict]) -> list[dict]:
    """Per metric: the two means over the episodes both define, their difference and p."""
    shared = sorted(set(a) & set(b))
    if len(shared) < 2:
        raise ValueError(f"the evaluations share {len(shared)} episode ids; a paired test needs at least 2")
    places = [(a[i].get("scene_index"), b[i].get("scene_index")) for i in shared]  # None: not recorded
    elsewhere = [i for i, (x, y) in zip(shared, places) if None not in (x, y) and x != y]
    if elsewhere:
        raise ValueError(f"episode {elsewhere[0]} (and {len(elsewhere) - 1} more) is played in different apartments "
                         "in the two evaluations: they are of different episodes (another split or set of "
                         "apartments), and a paired test between them means nothing")
    out = []
    for k in PAIRED_METRICS:
        x = np.array([a[i][k] for i in shared])
        y = np.array([b[i][k] for i in shared])
        keep = ~(np.isnan(x) | np.isnan(y))
        x, y = x[keep], y[keep]
        if len(x) == 0:  # e.g. FD when no shared episode found the humanoid in both
            out.append({"metric": k, "a": np.nan, "b": np.nan, "diff": np.nan, "p": np.nan, "n": 0})
            continue
        out.append({"metric": k, "a": x.mean(), "b": y.mean(), "diff": x.mean() - y.mean(), "p": paired_p(x - y),
                    "n": len(x)})
    return out


def paired_p(differences: np.ndarray) -> float:
    """Two-sided p of the paired t-test; with no spread in the differences t is 0 (all
    equal to 0: p = 1) or infinite (all equal to the same non-zero value: p = 0)."""
    if len(differences) < 2 or np.all(differences == differences[0]):
        return 1.0 if differences[0] == 0 else 0.0
    return float(stats.ttest_1samp(differences, 0.0).pvalue)


def paired_table(name_a: str, name_b: str, rows: list[dict], alpha: float = 0.05) -> str:
    lines = [f"| metric | {name_a} | {name_b} | difference | paired p | episodes |", "|---|---|---|---|---|---|"]
    for r in rows:
        mark = " (significant)" if r["p"] < alpha else " (not significant)"
        lines.append(f"| {r['metric']} | {r['a']:.3f} | {r['b']:.3f} | {r['diff']:+.3f} | {r['p']:.2g}{mark} "
                     f"| {r['n']} |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a", help="NAME=EVAL_DIR")
    parser.add_argument("b", help="NAME=EVAL_DIR, the same episodes")
    parser.add_argument("--run-a", help="the run of A's evaluation to compare, if it holds several")
    parser.add_argument("--run-b", help="the run of B's evaluation to compare, if it holds several")
    args = parser.parse_args(argv)
    (name_a, dir_a), (name_b, dir_b) = parse_row(args.a), parse_row(args.b)
    rows = paired_rows(read_episodes(dir_a, args.run_a), read_episodes(dir_b, args.run_b))
    print(paired_table(name_a, name_b, rows))


if __name__ == "__main__":
    main()
