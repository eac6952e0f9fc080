"""The two entry points, run as a user runs them (subprocesses, Hydra command lines)."""

import csv
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
TINY = ["env=easy", "logger=csv", "logger.progress=false", "algo.num_envs=4", "algo.rollout_steps=16",
        "algo.minibatches=2", "model.hidden_size=32", "model.cnn_channels=4", "model.perception_dim=32"]


def run(script, *overrides, cwd, wait=True, pipe=False):
    """The script in a subprocess; ``wait=False`` starts it and returns the process, its
    stderr a pipe to read with ``communicate`` when ``pipe``."""
    cmd = [sys.executable, str(ROOT / script), *overrides, f"hydra.run.dir={cwd}"]
    if not wait:
        return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL,
                                stderr=subprocess.PIPE if pipe else subprocess.DEVNULL, text=True)
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=600)


def curve(run_dir, name):
    return (Path(run_dir) / "csv" / "scalars" / f"{name}.csv").read_text().splitlines()


@pytest.mark.slow
def test_evaluate_prints_the_metrics_table_and_writes_episodes(tmp_path):
    proc = run("evaluate.py", "episodes=3", "num_envs=3", "env.max_steps=200", "videos=[2]", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "heuristic_episode2.gif").stat().st_size > 1000
    assert '"per_run"' in (tmp_path / "summary.json").read_text()
    assert "| heuristic (test, 3 episodes) |" in proc.stdout
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    assert [float(r["episode_id"]) for r in rows] == [0.0, 1.0, 2.0]
    assert all(float(r["episode_steps"]) <= 200 for r in rows)


@pytest.mark.slow
def test_entry_points_reject_bad_config(tmp_path):
    """Each entry point as a user runs it (a subprocess: the exit code and the message on
    stderr) for an error of each stage: Hydra's composition, the agent table, the run
    directory; the typed-config errors behind the same commands are composed in-process
    (one Python start each would dominate the test)."""
    cases = [  # (script, overrides, what stderr must name); started at once, as the start-up dominates
        ("evaluate.py", ["agent=ppo"], "agent='ppo' is unknown"),
        ("train.py", ["+exp=traj21"], "traj21"),
        ("train.py", [*TINY, "resume=true"], "no checkpoint under"),  # resume with nothing to resume
    ]
    procs = [subprocess.Popen([sys.executable, str(ROOT / script), *overrides, f"hydra.run.dir={tmp_path / str(i)}"],
                              cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
             for i, (script, overrides, _) in enumerate(cases)]
    from hydra import compose, initialize_config_dir

    from sda.config import eval_config, register_configs, train_config
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        for app, overrides, named in [("evaluate", ["envv.split=val"], "Could not override 'envv.split'"),
                                      ("config", ["+exp=traj20", "modle.hidden_size=3"], "'modle.hidden_size'"),
                                      ("config", ["+exp=traj20", "total_frames=many"], "total_frames"),
                                      ("config", ["model.traj_encoder=cnn", *TINY], "traj_encoder")]:
            build = eval_config if app == "evaluate" else train_config
            with pytest.raises(Exception, match=named):
                build(compose(app, overrides))
    for proc, (script, overrides, named) in zip(procs, cases):
        _, stderr = proc.communicate(timeout=600)
        assert proc.returncode != 0 and named in stderr, (script, overrides, stderr[-2000:])


@pytest.mark.slow
def test_killed_run_resumes_on_the_same_curve(tmp_path):
    args = ["+exp=traj5", *TINY, "total_frames=512", "checkpoint_every=128", "seed=3", "threads=1"]
    whole = tmp_path / "whole"
    reference = run("train.py", *args, cwd=whole, wait=False)  # beside the cut run: one thread each
    cut = tmp_path / "cut"
    proc = run("train.py", *args, cwd=cut, wait=False)
    deadline = time.time() + 300
    while not list((cut / "checkpoints").glob("ckpt_*.pt")) and time.time() < deadline:
        time.sleep(0.05)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    saved = sorted((cut / "checkpoints").glob("ckpt_*.pt"))
    assert saved and saved[-1].name != "ckpt_000000000512.pt", "the run ended before it could be killed"
    resumed = run("train.py", *args, "resume=true", cwd=cut)
    assert resumed.returncode == 0, resumed.stderr
    assert reference.wait(timeout=600) == 0
    for name in ("train/loss_objective", "train/loss_critic", "train/kl_approx"):
        assert curve(cut, name) == curve(whole, name), name


@pytest.mark.slow
def test_train_writes_curves_and_checkpoints_and_resume_auto_continues_the_same_curve(tmp_path):
    args = ["+exp=traj5", *TINY, "checkpoint_every=64", "seed=1", "threads=1"]
    whole = tmp_path / "whole"
    reference = run("train.py", *args, "total_frames=192", cwd=whole, wait=False)  # beside the others
    auto = tmp_path / "auto"
    first = run("train.py", *args, "total_frames=128", "resume=auto", cwd=auto)  # nothing there: a fresh start
    assert first.returncode == 0, first.stderr
    assert sorted(p.name for p in (auto / "checkpoints").iterdir()) == ["ckpt_000000000064.pt", "ckpt_000000000128.pt"]
    assert [r.split(",")[0] for r in curve(auto, "train/loss_objective")] == ["64", "128"]
    shutil.copytree(auto, tmp_path / "fresh")  # the same run, started fresh once more
    procs = {"again": run("train.py", *args, "total_frames=192", "resume=auto", cwd=auto, wait=False, pipe=True),
             "fresh": run("train.py", *args, "total_frames=128", cwd=tmp_path / "fresh", wait=False, pipe=True),
             "bad": run("train.py", *args, "resume=maybe", cwd=tmp_path / "bad", wait=False, pipe=True)}
    stderr = {name: proc.communicate(timeout=600)[1] for name, proc in procs.items()}
    assert procs["again"].returncode == 0, stderr["again"]  # a checkpoint: continue it
    assert procs["fresh"].returncode != 0 and "continue it with resume=true" in stderr["fresh"]
    assert [r.split(",")[0] for r in curve(tmp_path / "fresh", "train/loss_objective")] == ["64", "128"]  # untouched
    assert procs["bad"].returncode != 0 and "resume='maybe' is invalid: true, false or auto" in stderr["bad"]
    assert reference.wait(timeout=600) == 0
    assert curve(auto, "train/loss_objective") == curve(whole, "train/loss_objective")


@pytest.mark.slow
def test_a_sweep_file_launches_one_named_run_per_row_with_either_launcher(tmp_path):
    launchers = {"basic": [], "joblib": ["hydra.launcher.n_jobs=2"]}  # both sweeps at once
    procs = {launcher: subprocess.Popen(
        [sys.executable, str(ROOT / "train.py"), "-m", "+sweep=traj_encoder", "seed=0", *TINY, "total_frames=64",
         "checkpoint_every=64", "threads=1", f"hydra.sweep.dir={tmp_path / launcher}", f"hydra/launcher={launcher}",
         *extra], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        for launcher, extra in launchers.items()}
    for launcher, proc in procs.items():
        output, _ = proc.communicate(timeout=600)
        assert proc.returncode == 0, output[-3000:]
        assert ("Launching 2 jobs" if launcher == "basic" else "Joblib.Parallel(n_jobs=2") in output
        for job in ("traj20_seed0", "traj20_transformer_seed0"):
            assert (tmp_path / launcher / job / "checkpoints" / "ckpt_000000000064.pt").is_file()
        config = (tmp_path / launcher / "traj20_transformer_seed0" / ".hydra" / "config.yaml").read_text()
        assert "traj_encoder: transformer" in config


def _sweep_files():
    return sorted(p.stem for p in (ROOT / "sweeps").glob("*.yaml"))


@pytest.mark.parametrize("name", _sweep_files())
def test_every_sweep_file_composes_into_a_valid_config(name):
    """The first job of every sweep builds a valid TrainConfig or EvalConfig."""
    import yaml
    from hydra import compose, initialize_config_dir

    from sda.config import eval_config, register_configs, train_config

    text = (ROOT / "sweeps" / f"{name}.yaml").read_text()
    params = yaml.safe_load(text)["hydra"]["sweeper"]["params"]
    first = [f"{k}={str(v).split(',')[0]}" for k, v in params.items()]
    command = "evaluate.py" if "python evaluate.py -m" in text else "train.py"
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        if command == "train.py":
            extra = ["+exp=traj20", "init_from=RUN"] if name == "noise_finetune" else []
            cfg = train_config(compose("config", overrides=[f"+sweep={name}", *first, *extra]))
        else:
            cfg = eval_config(compose("evaluate", overrides=[f"+sweep={name}", *first]))
    settings = yaml.safe_load(text)
    for key in ("total_frames", "checkpoint_every", "episodes", "eval_episodes"):  # the file's own settings hold
        if key in settings:
            assert getattr(cfg, key) == settings[key], key


@pytest.mark.parametrize("launcher,target", [("slurm", "submitit_launcher.SlurmLauncher"),
                                             ("local", "joblib_launcher.JoblibLauncher")])
def test_cluster_and_local_launcher_configs_compose(launcher, target):
    proc = subprocess.run([sys.executable, str(ROOT / "train.py"), f"hydra/launcher={launcher}", "--cfg", "hydra"],
                          capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert target in proc.stdout


def sweep(*overrides, sweep_dir, wait=True):
    cmd = [sys.executable, str(ROOT / "train.py"), "-m", "+exp=traj5", *TINY, "env.max_steps=32", "seed=0,1",
           "total_frames=1024", "checkpoint_every=256", "resume=auto", "threads=1", *overrides,
           f"hydra.sweep.dir={sweep_dir}", "hydra.sweep.subdir=seed${seed}"]
    if not wait:  # its stderr goes to a file beside the sweep: a pipe nobody reads could fill and block it
        Path(sweep_dir).parent.mkdir(parents=True, exist_ok=True)
        with open(f"{sweep_dir}.stderr", "w") as stderr:  # its own process group, as a SLURM job step's
            return subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=stderr, text=True,
                                    start_new_session=True)
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=900)


@pytest.mark.slow
def test_a_sweep_stopped_by_sigterm_and_started_again_finishes_every_job_on_the_uninterrupted_curves(tmp_path):
    """With the basic launcher the job in progress checkpoints, the sweep stops with it and
    exits 75; with joblib's (hydra/launcher=local) the signal goes to the process group, as
    SLURM's and a terminal's do, and every job in progress checkpoints mid-segment."""
    from sda.train.interruption import EXIT_INTERRUPTED
    whole = sweep(sweep_dir=tmp_path / "whole", wait=False)  # beside the cut sweeps: one thread each
    proc = sweep(sweep_dir=tmp_path / "cut", wait=False)
    parallel = sweep("hydra/launcher=joblib", "hydra.launcher.n_jobs=2", sweep_dir=tmp_path / "parallel", wait=False)
    deadline = time.time() + 300
    cut_first, parallel_both = False, False
    while not (cut_first and parallel_both) and time.time() < deadline:  # each job past its first segment
        if not cut_first and list((tmp_path / "cut" / "seed0" / "checkpoints").glob("ckpt_*.pt")):
            proc.send_signal(signal.SIGTERM)
            cut_first = True
        if not parallel_both and all(list((tmp_path / "parallel" / f"seed{seed}" / "checkpoints").glob("ckpt_*.pt"))
                                     for seed in (0, 1)):
            os.killpg(parallel.pid, signal.SIGTERM)
            parallel_both = True
        time.sleep(0.05)
    assert proc.wait(timeout=300) == EXIT_INTERRUPTED, Path(f"{tmp_path / 'cut'}.stderr").read_text()[-3000:]
    assert parallel.wait(timeout=300) != 0  # the launching process ends with the signal at once
    assert not (tmp_path / "cut" / "seed1" / "checkpoints").exists()  # the sweep stopped with job 0
    logs = [tmp_path / "parallel" / f"seed{seed}" / "train.log" for seed in (0, 1)]
    stopped = "SIGTERM: stopped at a batch boundary"  # logged once the run directory is released
    deadline = time.time() + 300
    while not all(stopped in log.read_text() for log in logs) and time.time() < deadline:
        time.sleep(0.1)  # each joblib worker goes on until it has written its stop checkpoint
    assert all(stopped in log.read_text() for log in logs), [log.read_text()[-2000:] for log in logs]
    again = {name: sweep(*extra, sweep_dir=tmp_path / name, wait=False) for name, extra in
             {"cut": [], "parallel": ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"]}.items()}
    for name, restarted in again.items():
        assert restarted.wait(timeout=600) == 0, Path(f"{tmp_path / name}.stderr").read_text()[-3000:]
    assert whole.wait(timeout=600) == 0, Path(f"{tmp_path / 'whole'}.stderr").read_text()[-3000:]
    for name in ("cut", "parallel"):
        for seed in (0, 1):
            for scalar in ("train/loss_objective", "episode/return"):
                assert curve(tmp_path / name / f"seed{seed}", scalar) == curve(tmp_path / "whole" / f"seed{seed}",
                                                                                scalar), (name, seed, scalar)


def restated_defaults(node: dict, default, prefix: str = "") -> list[str]:
    """Keys of a YAML node whose value equals the dataclass ``default``'s (recursively)."""
    import dataclasses
    out = []
    for key, value in node.items():
        if key in ("defaults", "hydra"):
            continue
        assert hasattr(default, key), f"{prefix}{key} is not a field of {type(default).__name__}"
        field_default = getattr(default, key)
        if dataclasses.is_dataclass(field_default) and isinstance(value, dict):
            out += restated_defaults(value, field_default, f"{prefix}{key}.")
        elif value == field_default:
            out.append(f"{prefix}{key}")
    return out


def test_no_default_config_file_restates_a_dataclass_default():
    """One home for every default: the dataclasses are the schema, and the files Hydra
    composes by default (and env/reward=sda) say only what differs, so a TrainConfig() built
    in Python is the run sda-train starts (the presets that mirror Habitat pin their values
    on purpose and are not checked)."""
    import yaml

    from sda.config import EvalConfig, LoggerConfig, PPOConfig, TrainConfig
    from sda.models.config import ModelConfig
    from sda.sim.config import RewardConfig, SimConfig
    files = {"config.yaml": TrainConfig(), "evaluate.yaml": EvalConfig(), "algo/ppo.yaml": PPOConfig(),
             "model/sda.yaml": ModelConfig(), "logger/offline.yaml": LoggerConfig(),
             "env/reward/sda.yaml": RewardConfig()}
    for name, default in files.items():
        node = yaml.safe_load((ROOT / "conf" / name).read_text()) or {}
        assert restated_defaults(node, default) == [], name
    # env/search.yaml is the one home of the study's task, which TrainConfig's default reads;
    # env=train resets what it changes, to SimConfig's own values
    small = yaml.safe_load((ROOT / "conf" / "env" / "train.yaml").read_text())
    small.pop("defaults")
    assert small == {k: getattr(SimConfig(), k) for k in small}


def test_the_headline_command_trains_the_studys_task_and_budget_and_quick_is_one_preset():
    """``python train.py +exp=traj20`` trained 20,000 frames on the small task while the
    results are env=search runs of 5.12M frames; ``+preset=quick`` is the short try."""
    from hydra import compose, initialize_config_dir

    from sda.config import register_configs, train_config
    from sda.resources import env_preset
    from sda.sim.config import SimConfig, make_config
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        headline = train_config(compose("config", ["+exp=traj20"]))
        quick = train_config(compose("config", ["+exp=traj20", "+preset=quick"]))
        quick_easy = train_config(compose("config", ["+exp=traj20", "+preset=quick", "env=easy"]))
    assert headline.total_frames == 5_120_000 and headline.env == make_config(**env_preset("search"))
    assert (headline.transforms.traj_length, headline.model.privileged) == (20, "traj")
    assert quick.total_frames == 20_000 and quick.eval_every == 0 and quick.env == SimConfig()
    assert quick_easy.env == make_config(**env_preset("easy"))  # a task given on the command line wins


def test_a_config_built_in_python_is_the_one_the_command_line_trains():
    from hydra import compose, initialize_config_dir

    from sda.config import TrainConfig, register_configs, train_config
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        assert train_config(compose("config", [])).to_dict() == TrainConfig().to_dict()


@pytest.mark.parametrize("script, config_name", [("train.py", "config"), ("evaluate.py", "evaluate")])
def test_help_answers_from_the_config_files_with_hydras_own_text(script, config_name):
    """``--help`` took 6-15 s (torch, TorchRL and MuJoCo are imported before Hydra prints
    it); it now prints the same text as Hydra's help without importing torch."""
    from sda.commands import help_text
    probe = ("import runpy, sys; sys.argv = [{s!r}, '--help']; runpy.run_path({s!r}, run_name='__main__'); "
             "print('TORCH' if 'torch' in sys.modules else 'NO TORCH')").format(s=str(ROOT / script))
    fast = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert fast.stdout == help_text(config_name) + "\nNO TORCH\n"
    cli = "sda.train.cli" if script == "train.py" else "sda.eval.cli"
    hydra = subprocess.run([sys.executable, "-c", f"import sys; sys.argv = ['x', '--help']; from {cli} import main; "
                            "main()"], capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert hydra.stdout == help_text(config_name) + "\n"


def test_the_habitat_task_recipe_is_the_run_that_learned_to_follow():
    """``+recipe=habitat_task`` is ``+recipe=habitat algo=ppo algo.epochs=2`` (the Baseline run
    that first followed): Habitat's task, action distribution and detector channel, the
    project's PPO with the 2 epochs that run trained with."""
    from hydra import compose, initialize_config_dir

    from sda.config import PPOConfig, register_configs, train_config
    from sda.resources import env_preset
    from sda.sim.config import make_config
    register_configs()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        recipe = train_config(compose("config", ["+exp=baseline", "+recipe=habitat_task"]))
        spelled = train_config(compose("config", ["+exp=baseline", "+recipe=habitat", "algo=ppo", "algo.epochs=2"]))
    assert recipe.to_dict() == spelled.to_dict()
    assert recipe.env == make_config(**env_preset("habitat")) and recipe.algo == PPOConfig(epochs=2)
    assert (recipe.model.action_dist, recipe.model.detector) == ("habitat", "box_image")
