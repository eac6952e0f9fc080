"""Does a speed-up change what PPO learns per frame? Train the same seeds with two (or
more) variants of the training settings and compare their logged curves by quarter of the run.

    python benchmarks/learning_curves.py [--frames 245760] [--seeds 0,1] [--variants sync,overlapped]
    python benchmarks/learning_curves.py --variants sync,bf16 --out results/learning_curves  # keep the CSVs
    python benchmarks/learning_curves.py --exp baseline_hgps --frames 49152 --seeds 0,1,2 \
        env.num_scenes=1 env.max_steps=64 env.start_hidden=false   # any train.py overrides after the flags
    python benchmarks/learning_curves.py --stage1 results/study/traj20_robot_seed0 --exp traj20_robot \
        --variants adapter_envs32,adapter_envs64 --frames 204800 env=search ...   # stage 2: the adapter
    python benchmarks/learning_curves.py --variants ppo,habitat --heldout --frames 983040 --exp traj20_robot \
        --jobs 2 --threads 1 --plot curves.png env=search  # held-out S and F by frames and by wall time,
        # each seed's pair side by side

Every run is ``train.py +exp=EXP logger=csv`` with the given frames and seed, one checkpoint
per quarter; only the variant's overrides (VARIANTS) differ. Printed per variant: the mean
over seeds of each curve's mean in each quarter of the run (episode return, F, critic
explained variance), and for the last quarter's return each seed's value and Welch's
t-test between the first variant and each other one. With ``--stage1 RUN`` every run is
stage 2 on that stage-1 run, and the curves are the adapter's (held-out MSE and cosine of
z_hat at each checkpoint, training MSE); the test is on the last quarter's held-out MSE.
A collector that lags the policy (``overlapped``) or bfloat16 arithmetic cannot give the
same curve bit for bit; what matters is whether it learns as much per frame.

With ``--heldout`` every run also evaluates its policy on ``--eval-episodes`` val episodes
at each quarter (``eval_every``), and the comparison is on held-out S and F twice: at the
same frames (the last evaluation) and at the same wall time (each run's last evaluation
within the training time of the quickest run, counted from its ``time/frames_per_s`` log:
the training loop's own time, without start-up or the evaluations).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import tempfile
from pathlib import Path

from matplotlib.figure import Figure

from sda import commands
from sda.eval.compute import evaluations_in_time, training_seconds
from sda.eval.plots import read_curve
from sda.eval.tables import welch

ROOT = Path(__file__).resolve().parents[1]
CURVES = {"return": "episode/return", "F": "episode/F", "explained variance": "train/explained_variance"}
QUARTERS = 4
# variant name -> its train.py overrides (the reference is plain sync collection, float32)
VARIANTS = {
    "sync": ["algo.collector=sync"],
    "overlapped": ["algo.collector=overlapped"],
    "pipelined": ["algo.collector=pipelined"],
    # one pass over each batch (the default, Habitat's social-nav ppo_epoch: conf/algo/habitat.yaml)
    # against two (the default before, which the committed runs trained with)
    "epochs2": ["algo.collector=sync", "algo.epochs=2"],
    "epochs1": ["algo.collector=sync", "algo.epochs=1"],
    "bf16": ["algo.collector=sync", "model.cnn_precision=bfloat16"],
    "overlapped_bf16": ["algo.collector=overlapped", "model.cnn_precision=bfloat16"],
    # the batch shape and CNN width: before (32 sub-envs x 64 steps, 8/16 channels, what the
    # study trained with) and after (64 x 32, 4/8 channels: 1.6x the frames/s on an AVX2 CPU)
    "envs32x64_cnn8": ["algo.num_envs=32", "algo.rollout_steps=64", "model.cnn_channels=8"],
    "envs64x32_cnn4": ["algo.num_envs=64", "algo.rollout_steps=32", "model.cnn_channels=4"],
    # the project's PPO settings against Habitat 3.0's social-nav PPO (conf/algo/habitat.yaml)
    "ppo": ["algo=ppo"],
    "habitat": ["algo=habitat"],
    "habitat_network": ["algo=habitat", "model=habitat"],  # and its network (ResNet-18, 2-layer LSTM of 512)
    # stage 2 (with --stage1): the adapter's collection batch, before (32 sub-envs, each
    # sample replayed 4 times by 8 updates of 512) and after (64 sub-envs, replayed twice)
    "adapter_envs32": ["stage2.num_envs=32", "stage2.updates_per_batch=8"],
    "adapter_envs64": ["stage2.num_envs=64", "stage2.updates_per_batch=8"],
    # and its updates: 8 of 512 samples per 2,048-frame batch (each sample replayed twice) against 4
    "adapter_updates8": ["stage2.updates_per_batch=8"],
    "adapter_updates4": ["stage2.updates_per_batch=4"],
}
# with --stage1: the adapter's curves (held-out scores at each checkpoint, training loss)
STAGE2_CURVES = {"held-out mse": "heldout/mse", "held-out cosine": "heldout/cosine", "train mse": "train/mse"}
# with --heldout: the periodic evaluation on val episodes
HELDOUT_CURVES = {"held-out S": "heldout/S", "held-out F": "heldout/F"}


def quarter_means(run_dir: Path, name: str, frames: int) -> list[float]:
    """The mean of one logged curve in each quarter of the run's frames (NaN where nothing
    was logged: episode curves start when the first episode ends)."""
    quarters: list[list[float]] = [[] for _ in range(QUARTERS)]
    for step, value in zip(*read_curve(run_dir, name)):
        quarters[min(int(step - 1) * QUARTERS // frames, QUARTERS - 1)].append(float(value))
    return [statistics.fmean(q) if q else float("nan") for q in quarters]


def heldout_within(run_dir: Path, name: str, seconds: float) -> float:
    """The held-out metric of the run's last evaluation made within ``seconds`` of training
    (NaN if none was)."""
    times, values = evaluations_in_time(run_dir, name)
    return float(values[times <= seconds][-1]) if (times <= seconds).any() else float("nan")


def draw_heldout(runs: dict[str, list[Path]], out: Path) -> Path:
    """Held-out S and F of every run against frames and against training hours: one colour
    per variant, one line per seed."""
    fig = Figure(figsize=(11, 7))
    axes = fig.subplots(2, 2)
    for row, (label, name) in zip(axes, HELDOUT_CURVES.items()):
        for colour, (variant, run_dirs) in enumerate(runs.items()):
            for seed, run in enumerate(run_dirs):
                frames, values = read_curve(run, name)
                hours = evaluations_in_time(run, name)[0] / 3600
                style = dict(color=f"C{colour}", marker="o", ls="-" if seed == 0 else "--",
                             label=f"{variant}, seed {run.name.rsplit('_seed', 1)[1]}")
                row[0].plot(frames, values, **style)
                row[1].plot(hours, values, **style)
        row[0].set(xlabel="frames", ylabel=label)
        row[1].set(xlabel="training hours (the loop's own time)", ylabel=label)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=80)
    return out


def welch_line(label: str, values: dict[str, list[float]], reference: str) -> str:
    """Each variant's per-seed values, and its Welch test against the reference."""
    parts = []
    for variant, per_seed in values.items():
        part = f"{variant} {statistics.fmean(per_seed):.3f} (seeds {' '.join(f'{v:.3g}' for v in per_seed)})"
        if variant != reference and len(per_seed) > 1:
            part += f", vs {reference} {statistics.fmean(per_seed) - statistics.fmean(values[reference]):+.3f}" \
                    f" (Welch p {welch(per_seed, values[reference])[1]:.2f})"
        parts.append(part)
    return f"{label}: " + "; ".join(parts)


def compare_heldout(out: Path, variants: list[str], seeds: list[int], plot: str):
    """Held-out S and F at the same frames and at the same training wall time."""
    runs = {v: [out / f"{v}_seed{s}" for s in seeds] for v in variants}
    if plot:
        print(f"curves: {draw_heldout(runs, Path(plot))}")
    hours = {v: [training_seconds(r)[1][-1] / 3600 for r in rs] for v, rs in runs.items()}
    print(welch_line("training hours", hours, variants[0]))
    budget = min(min(h) for h in hours.values()) * 3600
    for label, name in HELDOUT_CURVES.items():
        at_end = {v: [float(read_curve(r, name)[1][-1]) for r in rs] for v, rs in runs.items()}
        print(welch_line(f"{label} at the same frames", at_end, variants[0]))
        in_time = {v: [heldout_within(r, name, budget) for r in rs] for v, rs in runs.items()}
        print(welch_line(f"{label} within {budget / 3600:.2f} h of training", in_time, variants[0]))


def train_command(variant: str, seed: int, frames: int, exp: str, run_dir: Path, threads: int,
                  overrides: list[str]) -> list[str]:
    """One run; ``resume=auto`` so that the benchmark started again on the same ``--out``
    continues an unfinished run and leaves a finished one as it is."""
    quarter = frames // QUARTERS
    return commands.train_command(f"+exp={exp}", "logger=csv", "logger.progress=false", f"seed={seed}",
                         f"total_frames={frames}", f"checkpoint_every={quarter}", *VARIANTS[variant],
                         f"threads={threads}", f"hydra.run.dir={run_dir}", "resume=auto", *overrides)


def train_side_by_side(commands: list[list[str]], jobs: int):
    """Run the commands ``jobs`` at a time, in order (seed by seed: with ``--jobs`` equal to
    the number of variants, every variant of a seed trains beside the others, under the
    same machine load, which is what a comparison by wall time needs)."""
    for start in range(0, len(commands), jobs):
        batch = [(cmd, subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
                 for cmd in commands[start:start + jobs]]
        for cmd, proc in batch:
            _, err = proc.communicate()
            if proc.returncode != 0:
                raise RuntimeError(f"{' '.join(cmd)} failed:\n{err[-3000:]}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=245_760, help="frames per run (a multiple of 8,192)")
    parser.add_argument("--seeds", default="0,1", help="training seeds, comma-separated")
    parser.add_argument("--variants", default="sync,overlapped",
                        help=f"comma-separated names of {list(VARIANTS)}; the first is the reference")
    parser.add_argument("--exp", default="traj20", help="the conf/exp row every run trains")
    parser.add_argument("--threads", type=int, default=0, help="torch threads per run (0: train.py's default)")
    parser.add_argument("--out", default="", help="keep the runs here (default: a temporary folder); "
                        "started again on the same folder, it continues where it stopped")
    parser.add_argument("--jobs", type=int, default=1,
                        help="runs at a time; the number of variants trains each seed's variants side by side")
    parser.add_argument("--stage1", default="", help="train stage 2 (the adapter) on this stage-1 run directory")
    parser.add_argument("--heldout", action="store_true",
                        help="evaluate at each quarter and compare held-out S and F by frames and by wall time")
    parser.add_argument("--plot", default="", help="with --heldout: draw held-out S and F against frames and "
                        "against training hours into this PNG")
    parser.add_argument("--eval-episodes", type=int, default=32, help="val episodes per evaluation (--heldout)")
    parser.add_argument("overrides", nargs="*", help="more train.py overrides, the same for every run")
    args = parser.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    variants = args.variants.split(",")
    unknown = sorted(set(variants) - set(VARIANTS))
    if unknown:
        parser.error(f"--variants: unknown {unknown}; choose from {list(VARIANTS)}")
    if args.frames % 8192:
        parser.error(f"--frames {args.frames}: use a multiple of 8,192 (4 quarters of whole 2,048-frame batches)")
    curves, judged = (STAGE2_CURVES, "held-out mse") if args.stage1 else (CURVES, "return")
    overrides = [*args.overrides, *(["stage=2", f"stage1_checkpoint={args.stage1}"] if args.stage1 else [])]
    if args.heldout:
        if args.stage1:
            parser.error("--heldout is for stage 1: stage 2 logs its held-out scores at each checkpoint already")
        curves = {**curves, **HELDOUT_CURVES}
        overrides += [f"eval_every={args.frames // QUARTERS}", f"eval_episodes={args.eval_episodes}",
                      "eval_video_steps=0"]
    if args.plot and not args.heldout:
        parser.error("--plot draws the held-out curves: add --heldout")
    if args.jobs < 1:
        parser.error(f"--jobs {args.jobs}: at least 1")
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(args.out or tmp)
        train_side_by_side([train_command(variant, seed, args.frames, args.exp, out / f"{variant}_seed{seed}",
                                          args.threads, overrides) for seed in seeds for variant in variants],
                           args.jobs)
        last: dict[str, list[float]] = {}
        for variant in variants:
            means = {label: [] for label in curves}
            for seed in seeds:
                for label, name in curves.items():
                    means[label].append(quarter_means(out / f"{variant}_seed{seed}", name, args.frames))
            last[variant] = [q[-1] for q in means[judged]]
            for label, per_seed in means.items():
                by_quarter = [statistics.fmean(values) for values in zip(*per_seed)]
                print(f"{variant:16s} {label:20s} by quarter: {' '.join(f'{v:8.3f}' for v in by_quarter)}",
                      flush=True)
        if args.heldout:
            compare_heldout(out, variants, seeds, args.plot)
    reference = variants[0]
    for variant in variants:
        line = f"last-quarter {judged}, {variant}: seeds {' '.join(f'{v:.4g}' for v in last[variant])}"
        if variant != reference and len(seeds) > 1:
            line += f"; vs {reference}: {statistics.fmean(last[variant]) - statistics.fmean(last[reference]):+.4g}" \
                    f" (Welch p {welch(last[variant], last[reference])[1]:.2f})"
        print(line)
    print(f"+exp={args.exp} {' '.join(overrides)}, {args.frames} frames per run, seeds {seeds}")


if __name__ == "__main__":
    main()
