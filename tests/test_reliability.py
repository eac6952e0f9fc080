"""Nothing saved is lost, and every bad input is named (run directories, full disks, junk
checkpoints, ids, seeds and types)."""

import json
import re

import gymnasium as gym
import numpy as np
import pytest
import torch

import sda  # noqa: F401  (registers the gymnasium id)
import sda.checkpoint as ckpt
from sda.checkpoint import Checkpoints, claim_run_dir, load_checkpoint
from sda.config import EvalConfig
from sda.envs import make_torchrl_env
from sda.eval.tables import TABLE_METRICS
from sda.sim.config import make_config
from sda.sim.simulator import SocialNavSim


# ------------------------------------------------------------------ typed keys
@pytest.mark.parametrize("app, overrides, unknown", [
    ("config", ["+algo.lrr=1"], ["algo.lrr"]), ("config", ["+model.foo=1"], ["model.foo"]),
    ("config", ["+env.max_stepz=5"], ["env.max_stepz"]), ("config", ["++algo.lrr=1"], ["algo.lrr"]),
    ("config", ["+bogus_key=1", "+env.reward.folow=2"], ["env.reward.folow", "bogus_key"]),
    ("evaluate", ["+episodez=3"], ["episodez"]), ("evaluate", ["+env.foo=1"], ["env.foo"])])
def test_a_key_added_with_plus_that_the_schema_lacks_is_refused_by_name(app, overrides, unknown):
    """Hydra refuses ``algo.lrr=1`` and suggests ``+algo.lrr=1``, which it then accepts
    without the schema's check: the typed config must refuse it, or the run goes on as if
    it had not been typed. Free-form dict fields (algo.slurm) still take any key."""
    from hydra import compose, initialize_config_dir

    from sda.config import eval_config, register_configs, train_config
    from sda.resources import config_dirs
    register_configs()
    build = train_config if app == "config" else eval_config
    with initialize_config_dir(str(config_dirs()[0]), version_base=None):
        with pytest.raises(ValueError, match=re.escape(f"unknown config key(s) {unknown}")):
            build(compose(app, overrides))
        assert train_config(compose("config", ["+algo.slurm.partition=gpu"])).algo.slurm == {"partition": "gpu"}


# ------------------------------------------------------------------ run directories
def test_a_fresh_start_over_an_existing_run_refuses_and_resume_is_allowed(tmp_path):
    Checkpoints(tmp_path / "checkpoints").save({"model": {}, "config": {}, "frames": 64}, 64)
    with pytest.raises(FileExistsError, match="continue it with resume=true, or start in a fresh directory"):
        with claim_run_dir(tmp_path, resume=False, what="training run"):
            pass
    with claim_run_dir(tmp_path, resume=True):
        pass
    (tmp_path / ".hydra").mkdir()
    with claim_run_dir(tmp_path / "fresh", resume=False):  # Hydra's own files do not count
        pass


@pytest.mark.parametrize("left", ["csv logs", "a killed first write"])
def test_a_start_that_crashed_before_its_first_checkpoint_can_be_started_again(tmp_path, left):
    """What ``algo.lr=inf`` or a SIGKILL during the first write left: no checkpoint, so
    nothing to resume, and a fresh start must not be refused either."""
    (tmp_path / "csv" / "scalars").mkdir(parents=True)
    (tmp_path / "csv" / "scalars" / "loss.csv").write_text("64,1.0\n")
    if left == "a killed first write":
        (tmp_path / "checkpoints").mkdir()
        (tmp_path / "checkpoints" / "ckpt_000000000064.tmp").write_bytes(b"half")
    with claim_run_dir(tmp_path, resume=False, what="training run"):
        pass
    assert not (tmp_path / "csv").exists()  # a fresh curve ...
    assert (tmp_path / "csv.stale" / "scalars" / "loss.csv").read_text() == "64,1.0\n"  # ... the old one kept


def test_resume_without_a_checkpoint_advises_the_fresh_start_that_works(tmp_path):
    from sda.train.logs import RunLogger
    from sda.train.stage1 import Stage1Trainer
    from tests.stage_runs import config
    (tmp_path / "csv").mkdir()
    trainer = Stage1Trainer(config(), tmp_path, RunLogger(tmp_path, "t", ["csv"], progress=False))
    with pytest.raises(FileNotFoundError, match="start without resume=true"):
        trainer.resume()
    with claim_run_dir(tmp_path, resume=False, what="training run"):  # ... which is then allowed
        pass


def test_a_second_process_on_a_running_directory_refuses_at_once(tmp_path):
    with claim_run_dir(tmp_path, resume=False, what="training run"):
        with pytest.raises(RuntimeError, match="in use by another training run"):
            with claim_run_dir(tmp_path, resume=True, what="training run"):
                pass
    with claim_run_dir(tmp_path, resume=True):  # released when the first run ends
        pass


def test_an_evaluation_directory_with_results_refuses_without_advising_resume(tmp_path):
    (tmp_path / "episodes.csv").write_text("S\n1.0\n")
    with pytest.raises(FileExistsError, match="episodes.csv.*evaluate into a fresh directory") as err:
        with claim_run_dir(tmp_path, resume=False, what="evaluation"):
            pass
    assert "resume" not in str(err.value)  # evaluate.py has no resume
    (tmp_path / "episodes.csv").write_text("")  # a 0-byte file a full disk left blocks nothing
    with claim_run_dir(tmp_path, resume=False, what="evaluation"):
        pass


# ------------------------------------------------------------------ checkpoints
def test_a_failed_write_deletes_its_partial_file_and_names_the_last_good_one(tmp_path, monkeypatch):
    checkpoints = Checkpoints(tmp_path)
    good = checkpoints.save({"model": {}, "config": {}, "frames": 64}, 64)

    def full_disk(state, path):
        open(path, "wb").write(b"partial")
        raise RuntimeError("[enforce fail at inline_container.cc:672] . unexpected pos 123")

    monkeypatch.setattr(ckpt.torch, "save", full_disk)
    with pytest.raises(OSError, match=r"could not write checkpoint .*ckpt_000000000128.pt.*MiB free.*"
                                      + good.name):
        checkpoints.save({"model": {}, "config": {}, "frames": 128}, 128)
    assert sorted(p.name for p in tmp_path.iterdir()) == [good.name]


def test_stale_partial_files_are_swept(tmp_path):
    (tmp_path / "ckpt_000000000128.tmp").write_bytes(b"half")
    Checkpoints(tmp_path).sweep_partial()
    assert list(tmp_path.iterdir()) == []


def test_resume_falls_back_past_an_unreadable_newest_checkpoint(tmp_path, caplog):
    checkpoints = Checkpoints(tmp_path)
    checkpoints.save({"model": {}, "config": {}, "frames": 64}, 64)
    (tmp_path / "ckpt_000000000128.pt").write_bytes(b"truncated")
    path, state = checkpoints.load_latest()
    assert path.name == "ckpt_000000000064.pt" and state["frames"] == 64
    assert "resuming from the previous checkpoint" in caplog.text


@pytest.mark.parametrize("content", [b"hello", b"a text file\n", None])
def test_every_non_checkpoint_file_gets_one_clear_message(tmp_path, content):
    path = tmp_path / "junk.pt"
    if content is None:
        torch.save({"weights": torch.zeros(2)}, path)  # a real torch file, but not ours
    else:
        path.write_bytes(content)
    with pytest.raises(ValueError, match="is not (a readable )?an? SDA checkpoint|is not a readable SDA") as err:
        load_checkpoint(path)
    assert "weights_only" not in str(err.value)


# ------------------------------------------------------------------ ids, seeds, types
def test_episode_ids_and_seeds_must_be_non_negative_integers():
    sim = SocialNavSim(make_config(), num_envs=1)
    for bad in (-1, 2.7, True):
        with pytest.raises(ValueError, match="episode ids must be non-negative integers"):
            sim.reset(episode_ids=[bad])
    with pytest.raises(ValueError, match="seeds must be non-negative integers"):
        sim.seed(-1)
    env = gym.make("sda/SocialNav-v0")
    with pytest.raises(ValueError, match="reset option episode_id must be non-negative integers"):
        env.reset(options={"episode_id": -1})
    _, info = env.reset(options={"episode_id": 3.0})
    assert info["episode_id"] == 3
    torch_env = make_torchrl_env(1)
    with pytest.raises(ValueError, match="seeds must be non-negative integers"):
        torch_env.set_seed(-1)


def test_boolean_actions_and_unknown_reset_options_are_refused():
    env = gym.make("sda/SocialNav-v0")
    env.reset(options={"episode_id": 0})
    with pytest.raises(ValueError, match="actions must be numbers"):
        env.step(np.array([True, False]))
    torch_env = make_torchrl_env(1)
    with pytest.raises(TypeError, match=r"unknown reset option\(s\) \['foo'\]"):
        torch_env.reset(foo=1)


def test_evaluation_ids_and_periods_are_checked():
    with pytest.raises(ValueError, match="videos=.*ids of evaluated episodes"):
        EvalConfig(videos=[-1])
    with pytest.raises(ValueError, match="hold_every=-1 is invalid"):
        EvalConfig(hold_every=-1)
    with pytest.raises(ValueError, match="seeds=.*non-negative"):
        EvalConfig(seeds=[-1])


# ------------------------------------------------------------------ threads
def test_threads_default_to_the_cores_shared_by_the_jobs(monkeypatch):
    import os

    from sda import config
    from sda.config import apply_threads
    monkeypatch.setattr(config, "busy_cores", lambda: 0.0)  # as on an idle machine, whatever runs beside
    before = torch.get_num_threads()
    try:
        assert apply_threads(0, jobs=2) == torch.get_num_threads() == max((os.cpu_count() or 1) // 2, 1)
        assert apply_threads(3) == torch.get_num_threads() == 3
    finally:
        torch.set_num_threads(before)


def test_checkpoints_from_before_a_setting_existed_load_with_the_value_they_were_trained_with(tmp_path):
    path = tmp_path / "old.pt"
    torch.save({"model": {}, "frames": 64, "config": {"transforms": {"traj_length": 20}}}, path)
    assert load_checkpoint(path)["config"]["transforms"] == {"traj_window": "current", "traj_length": 20}


def test_a_device_this_machine_lacks_is_named():
    from sda.config import TrainConfig
    with pytest.raises(ValueError, match="device='gpu' is invalid"):
        TrainConfig(device="gpu")
    if not torch.cuda.is_available():
        with pytest.raises(ValueError, match="no CUDA GPU"):
            TrainConfig(device="cuda")


# ------------------------------------------------------------------ bad values, named
@pytest.mark.parametrize("section, key, value, message", [
    ("algo", "lr", float("inf"), "must be finite"),
    ("algo", "max_grad_norm", float("inf"), "must be finite"),
    ("algo", "entropy_coef", 1e30, "must be <= 1"),
    ("algo", "lr", 10.0, "must be <= 1"),
    ("env", "human_speed", float("inf"), "must be finite"),
    ("env", "scene_width", [8.0, float("nan")], "must be finite"),
    ("model", "proximity_coef", float("nan"), "must be finite"),
])
def test_non_finite_and_absurd_floats_are_refused_naming_the_key(section, key, value, message):
    import dataclasses

    from sda.config import TrainConfig
    cfg = TrainConfig()
    with pytest.raises(ValueError, match=rf"{section}\.{key}=.* is invalid: {message}"):
        dataclasses.replace(cfg, **{section: dataclasses.replace(getattr(cfg, section), **{key: value})})


def test_a_device_sda_does_not_support_is_refused_before_anything_is_written():
    from sda.config import TrainConfig
    for device in ("mps", "xpu:0", "meta"):
        with pytest.raises(ValueError, match=f"device='{device}' is not supported: SDA runs its networks on"):
            TrainConfig(device=device)


@pytest.mark.parametrize("episode_id", [2**64 - 1, 2**63, float("nan"), float("inf"), [1, 2]])
def test_a_bad_episode_id_reset_option_is_named(episode_id):
    env = gym.make("sda/SocialNav-v0")
    with pytest.raises(ValueError, match="episode_id"):
        env.reset(options={"episode_id": episode_id})
    sim = SocialNavSim(make_config(), num_envs=1)
    if np.ndim(episode_id) == 0:
        with pytest.raises(ValueError, match="episode ids must be non-negative integers below 2\\*\\*63"):
            sim.reset(episode_ids=[episode_id])


def _checkpoint_with(tmp_path, stage1_run, change):
    state = load_checkpoint(ckpt.resolve_checkpoint(stage1_run))
    change(state)
    path = tmp_path / "edited.pt"
    torch.save(state, path)
    return path


def test_a_checkpoint_with_a_malformed_config_newer_keys_or_no_weights_says_so(tmp_path, stage1_run):
    from sda.models.loading import load_agent
    cases = {
        "malformed config: its 'env' section is a str": lambda s: s["config"].update(env="junk"),
        "malformed config: its 'model' section is missing": lambda s: s["config"].pop("model"),
        r"this version of SDA .* does not know: model\.from_the_future; .*newer version":
            lambda s: s["config"]["model"].update(from_the_future=1),
        "holds no model weights": lambda s: s.update(model={}),
        "weights of another network": lambda s: s["model"].pop(next(iter(s["model"]))),
    }
    for message, change in cases.items():
        with pytest.raises(ValueError, match=message):
            load_agent(_checkpoint_with(tmp_path, stage1_run, change), "stage1", sim=make_config())


def test_resuming_a_stage_2_directory_as_stage_1_names_the_stage(tmp_path, stage1_run):
    from sda.train.logs import RunLogger
    from sda.train.stage1 import Stage1Trainer
    from tests.stage_runs import config, stage2
    stage2(tmp_path, stage1_run, frames=64).train()
    run = tmp_path / "stage2"
    trainer = Stage1Trainer(config(), run, RunLogger(run, "again", ["csv"], progress=False))
    with pytest.raises(ValueError, match="resume=true with stage=1, but .* holds a stage-2 run"):
        trainer.resume()


# ------------------------------------------------------------------ reports
def _summary(folder, episodes=2, split="test"):
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps({"agent": "random", "split": split, "episodes": episodes,
                                                     "per_run": {"0": {k: 0.5 for k in TABLE_METRICS}}}))
    return folder


def test_the_report_names_a_corrupt_summary_a_repeated_row_and_rows_of_other_episodes(tmp_path, capsys):
    from sda.eval.report import main
    good, other = _summary(tmp_path / "a"), _summary(tmp_path / "b", episodes=100)
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "summary.json").write_text("")
    empty = f"{tmp_path / 'empty' / 'summary.json'} is not valid JSON"
    for argv, message in ((["A=" + str(tmp_path / "empty")], empty),
                          ([f"A={good}", f"A={good}"], "row name 'A' is given twice"),
                          ([f"A={good}", f"B={other}"], "rows were evaluated on different episodes.*A: split test, "
                                                        "2 episodes; B: split test, 100 episodes")):
        with pytest.raises(SystemExit) as exit_:
            main([*argv, "--reference", "A"])
        assert exit_.value.code == 2
        assert re.search(message, capsys.readouterr().err)


@pytest.mark.parametrize("change, message", [
    ({"per_run": {}}, "'per_run' holds no run's metrics"), ({"per_run": [1, 2]}, "'per_run' holds no run's metrics"),
    ({"per_run": {"r": {"S": 1.0}}}, r"run 'r' lacks a number for \['SPS', 'F'"),
    ({"per_run": {"r": {k: "text" for k in ("S", "SPS", "F", "CR", "BYR", "TD", "FD", "ES")}}}, "lacks a number"),
    ({"episodes": "100"}, r"'episodes' is '100' \(str\), not a whole number")])
def test_the_report_names_what_is_wrong_inside_a_summary(tmp_path, capsys, change, message):
    """A summary with no runs became an "n/a" row with exit 0; a missing metric, a list or
    text gave Python's own errors; "100" against 100 was shown as 100 and 100."""
    from sda.eval.report import main
    folder = _summary(tmp_path / "a")
    summary = json.loads((folder / "summary.json").read_text()) | change
    (folder / "summary.json").write_text(json.dumps(summary))
    with pytest.raises(SystemExit) as exit_:
        main([f"A={folder}", "--reference", "A"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert re.search(message, err) and "summary.json" in err, err


def test_a_report_row_without_a_name_is_refused(tmp_path, capsys):
    from sda.eval.report import main
    with pytest.raises(SystemExit):
        main([f"={_summary(tmp_path / 'a')}", "--reference", "A"])
    assert "has no name: give NAME=EVAL_DIR" in capsys.readouterr().err


# ------------------------------------------------------------------ full disks, quiet waste
def test_an_evaluation_onto_a_full_disk_names_the_path_and_leaves_nothing(tmp_path, monkeypatch):
    import errno
    from pathlib import Path

    from sda.eval.runner import write_evaluation
    real = Path.write_text

    def full(self, text, *args, **kwargs):
        if self.name.startswith("summary.json"):
            raise OSError(errno.ENOSPC, "No space left on device")
        return real(self, text, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", full)
    with pytest.raises(OSError, match=r"could not write .*summary.json \(No space left on device\); .* MiB free"):
        write_evaluation(tmp_path, [{"run": "0", "S": 1.0}], {"agent": "random"})
    assert list(tmp_path.iterdir()) == []


def test_a_log_that_cannot_be_written_fails_the_run(tmp_path):
    import logging

    from sda.checkpoint import log_files_checked

    class FullDisk(logging.FileHandler):
        def emit(self, record):
            try:
                raise OSError(28, "No space left on device")
            except OSError:
                self.handleError(record)

    handler = FullDisk(tmp_path / "evaluate.log")
    logging.getLogger().addHandler(handler)
    try:
        with pytest.raises(OSError, match=r"could not write the log .*evaluate.log.*MiB free"):
            with log_files_checked():
                logging.getLogger("sda").warning("a line")
        with log_files_checked():  # the handler is itself again afterwards
            pass
    finally:
        logging.getLogger().removeHandler(handler)
        handler.close()


def test_an_evaluation_builds_no_more_envs_than_episodes(caplog, monkeypatch):
    from sda.eval import runner
    built = []
    real = runner.AGENTS["random"]
    monkeypatch.setitem(runner.AGENTS, "random", lambda run, cfg: (built.append(cfg.num_envs), real(run, cfg))[1])
    rows, _ = runner.evaluate(EvalConfig(agent="random", episodes=2, num_envs=1000, progress=False,
                                         env=make_config(split="test", max_steps=10)))
    assert built == [2] and len(rows) == 2 and "num_envs=1000 is more than the 2 episodes" in caplog.text


def test_automatic_threads_leave_the_cores_other_processes_keep_busy():
    import os
    import subprocess
    import sys
    import time

    from sda.config import apply_threads, busy_cores
    before = torch.get_num_threads()
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.5)
        assert busy_cores() > 0.5
        assert apply_threads(0) <= max((os.cpu_count() or 1) - 1, 1)
    finally:
        spinner.kill()
        torch.set_num_threads(before)


def test_seeds_videos_and_sub_envs_are_checked_where_they_are_given():
    from sda.config import PPOConfig, TrainConfig
    with pytest.raises(ValueError, match=r"seeds=\[\] is invalid: at least one seed"):
        EvalConfig(seeds=[])
    with pytest.raises(ValueError, match="videos=.* is invalid: ids of evaluated episodes, 0 to episodes - 1 = 7"):
        EvalConfig(videos=[99999])
    with pytest.raises(ValueError, match=r"algo.num_envs asks for 10,000,000 sub-envs .* GiB are available"):
        TrainConfig(algo=PPOConfig(num_envs=10_000_000, minibatches=1), total_frames=10**9, checkpoint_every=10**9)
    with pytest.raises(ValueError, match=r"num_envs asks for 10,000,000 sub-envs"):
        EvalConfig(num_envs=10_000_000, episodes=10_000_000)


# ------------------------------------------------------------------ hangs and types
@pytest.mark.parametrize("num_envs, error, match", [(10**7, ValueError, "num_envs asks for 10,000,000 sub-envs"),
                                                    (2.5, TypeError, "whole number of sub-envs, got 2.5"),
                                                    ("2", TypeError, "whole number of sub-envs, got '2'")])
def test_the_gym_vector_env_checks_its_size_before_building(num_envs, error, match):
    """``make_vec`` with ten million sub-envs grew without answer; a float or a string
    failed deep inside numpy. Every simulator checks its count and memory first."""
    with pytest.raises(error, match=match):
        gym.make_vec("sda/SocialNavSearch-v0", num_envs=num_envs, vectorization_mode="vector_entry_point")


@pytest.mark.parametrize("key, value", [("scene_width", [1000.0, 1000.0]), ("scene_depth", [10.0, 61.0]),
                                        ("scene_rooms", [3, 1000])])
def test_an_apartment_no_reset_could_search_in_time_is_refused(key, value):
    """``env.scene_width=[1000,1000]`` hung an evaluation with no output (a 10^8-cell grid)."""
    with pytest.raises(ValueError, match=f"env.{key}=.* is invalid: .*<= max <="):
        make_config(**{key: value})


def test_a_missing_extra_names_the_extra_to_install(monkeypatch):
    """Without scikit-learn, ``python -m sda.eval.latent`` says to install sda[analysis]
    instead of a bare ModuleNotFoundError."""
    import importlib
    import sys
    monkeypatch.setitem(sys.modules, "sklearn", None)  # as if it were not installed
    for name in [m for m in sys.modules if m.startswith("sklearn.")]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.delitem(sys.modules, "sda.eval.latent", raising=False)
    with pytest.raises(ModuleNotFoundError, match=re.escape("pip install 'sda[analysis]'")):
        importlib.import_module("sda.eval.latent")


@pytest.mark.parametrize("key, value", [("success_follow_steps", -5), ("yield_speed", -1.0), ("human_speed", 1e30),
                                        ("max_lin_vel", 100.0), ("backup_yield_distance", 0.0)])
def test_a_task_setting_outside_what_its_metric_means_is_refused(key, value):
    """``env.human_speed=1e30`` scored S = 1.0; negative follow steps or yield speed were
    accepted and changed ES and BYR without a word."""
    with pytest.raises(ValueError, match=f"env.{key}="):
        make_config(**{key: value})


@pytest.mark.parametrize("setting", [{"collector": "overlapped"}, {"collector": "multi_sync", "workers": 2}])
def test_stage2_refuses_collection_settings_it_would_ignore(setting):
    """Stage 2 collects with its own in-process collector: ``algo.collector`` and
    ``algo.workers`` were silently ignored there; they are refused by name."""
    from sda.config import PPOConfig, TrainConfig
    with pytest.raises(ValueError, match=f"algo.collector={setting['collector']!r} does not apply to stage=2"):
        TrainConfig(stage=2, stage1_checkpoint="RUN", algo=PPOConfig(**setting))
    assert TrainConfig(stage=2, stage1_checkpoint="RUN").stage == 2


# ------------------------------------------------------------------ edited or damaged checkpoints
def _set(path, value):
    def change(state):
        where = state["config"]
        for key in path[:-1]:
            where = where[key]
        where[path[-1]] = value
    return change


def _nan_weight(state):
    name = next(iter(state["model"]))
    state["model"][name] = torch.full_like(state["model"][name], float("nan"))


@pytest.mark.parametrize("change, message", [
    (lambda s: s.update(config=5), "malformed config: it is an int, not a mapping of config sections"),
    (_set(["model"], [1, 2]), "malformed config: its 'model' section is a list"),
    (_set(["transforms"], "abc"), "malformed config: its 'transforms' section is a str"),
    (lambda s: s.update(frames="abc"), "malformed frame count 'abc'"),
    (_set(["model", "latent_dim"], "abc"), "invalid config setting: model.latent_dim='abc' has the wrong type"),
    (_set(["model", "latent_dim"], -4), "invalid config setting: model.latent_dim=-4 is invalid"),
    (_set(["env", "hfov_deg"], float("nan")), "invalid config setting: env.hfov_deg=nan is invalid"),
    (_nan_weight, r"weights that are not finite \(NaN or inf\) in its 'model' entry: 1 tensor")])
def test_an_edited_checkpoint_is_refused_naming_the_file_and_the_entry(tmp_path, stage1_run, change, message):
    """A config of the wrong type crashed in the legacy-defaults merge (TypeError); a bad
    value inside it was reported as if typed on the command line; NaN weights loaded and
    failed later as NaN actions. Every reader goes through ``load_checkpoint``."""
    from sda.models.loading import load_agent
    path = _checkpoint_with(tmp_path, stage1_run, change)
    with pytest.raises(ValueError, match=message) as refused:
        load_agent(path, "stage1")
    assert str(path) in str(refused.value)


def test_resume_skips_a_newest_checkpoint_with_nan_weights_for_the_one_before(tmp_path, stage1_run, caplog):
    folder = stage1_run / "checkpoints"
    newest = Checkpoints(folder).latest()
    state = load_checkpoint(newest)
    _nan_weight(state)
    torch.save(state | {"frames": state["frames"] + 64}, folder / f"ckpt_{state['frames'] + 64:012d}.pt")
    path, _ = Checkpoints(folder).load_latest()
    assert path == newest and "not finite" in caplog.text


def test_a_stage2_checkpoint_with_wrong_or_empty_adapter_weights_names_the_file(tmp_path, stage1_run):
    from sda.models.loading import load_agent
    from tests.stage_runs import stage2
    stage2(tmp_path, stage1_run, frames=64).train()
    source = Checkpoints(tmp_path / "stage2" / "checkpoints").latest()
    for adapter, message in (({}, "holds no adapter weights"), ({"x": torch.zeros(3)}, "adapter weights of another "
                                                                                         "network.* 1 unexpected")):
        state = load_checkpoint(source) | {"adapter": adapter}
        path = tmp_path / "edited_stage2.pt"
        torch.save(state, path)
        with pytest.raises(ValueError, match=message) as refused:
            load_agent(path, "stage2")
        assert str(path) in str(refused.value)


def test_a_junk_line_in_a_csv_log_is_dropped_on_resume_with_a_warning_naming_it(tmp_path, caplog):
    from sda.train.logs import RunLogger
    logger = RunLogger(tmp_path, "x", ["csv"], progress=False)
    logger.log({"train/loss": 1.0}, step=64)
    logger.log({"train/loss": 2.0}, step=128)
    path = logger.scalars_dir / "train" / "loss.csv"
    path.write_text(path.read_text() + "garbage here\n")
    logger.truncate(64)
    assert path.read_text().splitlines() == ["64,1.0"]
    assert f"{path} line 3 is not 'step,value'" in caplog.text


def test_files_beside_the_checkpoints_that_sda_did_not_write_are_left_alone(tmp_path, stage1_run, capsys):
    folder = stage1_run / "checkpoints"
    backup = folder / "ckpt_backup.pt"
    backup.write_bytes((folder / Checkpoints(folder).latest().name).read_bytes())
    (folder / "ckpt_notes.txt").write_text("mine")
    Checkpoints(folder).sweep_partial()
    ckpt.main(["frames", str(stage1_run)])
    assert capsys.readouterr().out.strip() == "64"
    assert backup.exists() and (folder / "ckpt_notes.txt").exists()
    assert backup not in Checkpoints(folder).all()


def test_a_sidecar_named_newest_only_is_kept_beside_the_newest_checkpoint_alone(tmp_path):
    checkpoints = Checkpoints(tmp_path, newest_only=(".replay",))
    for frames in (64, 128, 192):
        checkpoints.save({"model": {}, "config": {}, "frames": frames}, frames,
                         {".replay": lambda p: p.write_text("buffer"), ".run": lambda p: p.write_text("state")})
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "ckpt_000000000128.pt", "ckpt_000000000128.run", "ckpt_000000000192.pt", "ckpt_000000000192.replay",
        "ckpt_000000000192.run"]


def test_stage2_says_the_disk_its_replay_buffer_needs_before_it_starts(tmp_path, stage1_run, caplog):
    from sda.models.stage2 import replay_sample_bytes
    from tests.stage_runs import MODEL, S2, stage2
    caplog.set_level("INFO", logger="sda.train.stage2")
    trainer = stage2(tmp_path, stage1_run, frames=64)
    sample = replay_sample_bytes(MODEL, S2, trainer.stage1.obs)
    assert sample == 4 * (S2.history * (MODEL.perception_dim + 2) + MODEL.latent_dim)
    assert (f"replay buffer takes up to {2 * S2.buffer_size * sample / 2**20:.0f} MiB on disk when full "
            f"(stage2.buffer_size={S2.buffer_size} samples of {sample} bytes)") in caplog.text


# ------------------------------------------------------------------ settings that cannot work
def test_a_network_larger_than_the_memory_is_refused_naming_the_setting():
    from sda.models.config import ModelConfig, ObsShape
    from sda.models.policy import build_agent
    with pytest.raises(ValueError, match=r"model.hidden_size asks for a recurrent core of [\d,]+ parameters"):
        build_agent(ModelConfig(hidden_size=100_000_000), ObsShape(cameras=1, height=24, width=32, traj_length=20))


def test_the_zoo_command_refuses_negative_threads_by_name(capsys):
    from sda.zoo import main
    with pytest.raises(SystemExit) as exit_:
        main(["eval", "baseline", "--threads", "-1"])
    assert exit_.value.code == 2
    assert "argument --threads: '-1' is not a whole number >= 0" in capsys.readouterr().err


def test_a_command_onto_a_full_disk_stops_before_hydra_writes_and_names_the_disk(tmp_path, monkeypatch):
    """Hydra wrote ``.hydra/`` and an empty log, then failed with a bare OSError."""
    import sys

    from sda.eval import cli
    monkeypatch.setattr(ckpt, "free_mib", lambda folder: 0.5)
    out = tmp_path / "new" / "eval"
    monkeypatch.setattr(sys, "argv", ["evaluate.py", "agent=random", f"hydra.run.dir={out}"])
    with pytest.raises(SystemExit, match=rf"only 0.5 MiB free on the disk of {tmp_path}, too little for the "
                                         "evaluation's outputs"):
        cli.main()
    assert list(tmp_path.iterdir()) == []


def test_an_evaluation_refused_in_a_training_directory_says_it_holds_a_training_run(tmp_path):
    (tmp_path / "checkpoints").mkdir()
    (tmp_path / "checkpoints" / "ckpt_000000000064.pt").write_bytes(b"x")
    with pytest.raises(FileExistsError, match=r"holds the outputs of a training run \(checkpoints/ckpt_0+64.pt\); "
                                              r"evaluate into another directory .*; the training run there is kept"):
        with claim_run_dir(tmp_path, resume=False, what="evaluation"):
            pass


def test_a_start_distance_no_scene_can_hold_is_warned_and_counted(caplog):
    from sda.eval.runner import METRIC_NAMES, summary_of
    sim = SocialNavSim(make_config(min_start_distance=1000.0), num_envs=2)
    sim.reset(episode_ids=[0, 1])
    assert not sim.start_rules_met.any()
    assert caplog.text.count("no start meets env.min_start_distance=1000") == 1  # once, not every episode
    rows = [{"run": "0", "start_rules_met": 0.0} | dict.fromkeys(METRIC_NAMES, 0.0) for _ in range(2)]
    assert summary_of(rows, "random", "test", 2, {})["start_rules_missed"] == 2


def test_wandb_keeps_its_debug_logs_in_the_run_directory(tmp_path):
    """wandb-core left a debug log per run under ~/.cache/wandb/logs."""
    import os
    import subprocess
    import sys
    home, run = tmp_path / "home", tmp_path / "run"
    code = ("from sda.train.logs import RunLogger; "
            f"l = RunLogger({str(run)!r}, 'x', ['csv', 'wandb'], wandb_mode='offline', progress=False); "
            "l.log({'a': 1.0}, step=1); l.close()")
    env = {k: v for k, v in os.environ.items() if not k.startswith(("WANDB_", "XDG_"))} | {"HOME": str(home)}
    subprocess.run([sys.executable, "-c", code], env=env, check=True, timeout=300)
    assert list((run / "wandb" / "logs").glob("core-debug-*.log"))
    assert not (home / ".cache" / "wandb").exists()
