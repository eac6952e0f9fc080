"""The README's picture: a frame strip of a committed stage-2 policy (no privileged
input) finding and following the humanoid on a test episode of env=search.

    python scripts/readme_figure.py [--run results/study/traj20_robot_stage2_boxes_seed0] [--episode 97]

Plays the episode deterministically with the evaluation's own agent builder and writes
``docs/assets/episode.png`` (the moments: the start, the first sight and three moments of following).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from hydra import compose, initialize_config_dir

from sda.config import eval_config, register_configs
from sda.envs.recording import record_policy_episode, write_strip
from sda.eval.agents import AGENTS
from sda.resources import config_dirs

ROOT = Path(__file__).resolve().parents[1]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", default="results/study/traj20_robot_stage2_boxes_seed0")
    parser.add_argument("--episode", type=int, default=97)
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "assets" / "episode.png")
    args = parser.parse_args()
    register_configs()
    with initialize_config_dir(str(config_dirs()[0]), version_base=None):
        cfg = eval_config(compose("evaluate", ["agent=stage2", f"checkpoints=[{args.run}]", "+env=search",
                                               "env.split=test", "progress=false"]))
    sim = cfg.env
    env, policy = AGENTS["stage2"](args.run, cfg)(sim, 1)
    scene, frames = record_policy_episode(env, policy, args.episode, every=5)
    env.close()
    first = frames[-1].step
    evaluation = ROOT / "results" / "study" / "eval_sda_stage2_boxes" / "episodes.csv"
    for row in csv.DictReader(open(evaluation)):
        if row["run"] == args.run and int(float(row["episode_id"])) == args.episode:
            first = int(float(row["first_encounter_step"]))
    steps = [0, first, first + 150, first + 400, first + 700]
    args.out.parent.mkdir(parents=True, exist_ok=True)
    print(write_strip(scene, frames, args.out, steps, hfov_deg=sim.hfov_deg, max_depth=sim.max_depth))


if __name__ == "__main__":
    main()
