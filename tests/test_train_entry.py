import csv
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run(*overrides, cwd):
    return subprocess.run([sys.executable, str(ROOT / "train.py"), *overrides, f"hydra.run.dir={cwd}"],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)


def test_main_job_prints_the_metrics_table_and_writes_episodes(tmp_path):
    proc = run("episodes=3", "num_envs=3", "env.max_steps=200", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "| heuristic (test, 3 episodes) |" in proc.stdout
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    assert [float(r["episode_id"]) for r in rows] == [0.0, 1.0, 2.0]
    assert all(float(r["episode_steps"]) <= 200 for r in rows)


def test_main_job_rejects_bad_config(tmp_path):
    proc = run("envv.split=val", cwd=tmp_path)
    assert proc.returncode != 0 and "Key 'envv' not in 'MainConfig'" in proc.stderr
    proc = run("env.speed_mode=sprint", cwd=tmp_path)
    assert proc.returncode != 0 and "speed_mode" in proc.stderr
    proc = run("agent=ppo", cwd=tmp_path)
    assert proc.returncode != 0 and "agent='ppo' is unknown" in proc.stderr
