"""Stage 2 in process: the adapter learns z while every stage-1 weight stays as it was."""

import pytest
import torch

from sda.checkpoint import load_checkpoint
from sda.models.config import ModelConfig
from tests.stage_runs import MODEL, stage2


def read(run, name):
    return [float(r.split(",")[1]) for r in (run / "csv" / "scalars" / f"{name}.csv").read_text().splitlines()]


@pytest.mark.slow
@pytest.mark.parametrize("precision", ["float32", "bfloat16"])
def test_adapter_learns_z_and_stage1_weights_stay_bit_identical(tmp_path, stage1_run, precision):
    """Also with the adapter computing in bfloat16 (``stage2.adapter_precision``)."""
    import dataclasses

    from tests.stage_runs import S2
    before = load_checkpoint(next((stage1_run / "checkpoints").glob("*.pt")))["model"]
    trainer = stage2(tmp_path, stage1_run, stage2=dataclasses.replace(S2, adapter_precision=precision))
    trainer.train()
    after = trainer.stage1.modules.state_dict()
    assert before.keys() == after.keys()
    for key in before:
        assert torch.equal(before[key], after[key]), key
    saved = load_checkpoint(trainer.checkpoints.latest())
    for key in before:
        assert torch.equal(before[key], saved["model"][key]), key
    mse = read(trainer.out_dir, "train/mse")
    assert len(mse) == 16 and sum(mse[-4:]) < 0.5 * sum(mse[:4])
    heldout = read(trainer.out_dir, "heldout/cosine")
    assert len(heldout) == 2 and heldout[-1] > 0.5


def test_stage1_checkpoint_problems_are_named(tmp_path, stage1_run):
    with pytest.raises(ValueError, match="needs stage1_checkpoint"):
        stage2(tmp_path, "")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        stage2(tmp_path, tmp_path / "missing.pt")
    with pytest.raises(FileNotFoundError, match="no checkpoint under"):
        stage2(tmp_path, tmp_path)
    other = ModelConfig(**{**MODEL.__dict__, "latent_dim": 16})
    with pytest.raises(ValueError, match="model.latent_dim: checkpoint 8, config 16"):
        stage2(tmp_path, stage1_run, model=other)


@pytest.mark.slow
def test_stage2_resume_restores_the_adapter(tmp_path, stage1_run):
    trainer = stage2(tmp_path, stage1_run, frames=512)
    trainer.train()
    again = stage2(tmp_path, stage1_run, frames=512)
    again.resume()
    for a, b in zip(trainer.adapter.state_dict().values(), again.adapter.state_dict().values()):
        assert torch.equal(a, b)
    assert again.frames == 512


def test_act_with_z_deploys_the_true_latent(tmp_path, stage1_run):
    import dataclasses

    from tests.stage_runs import S2
    trainer = stage2(tmp_path, stage1_run, stage2=dataclasses.replace(S2, act_with="z"))
    env = trainer.make_env_factory()(seed=0)
    td = trainer.policy(env.reset())
    z = trainer.agent.true_latent(td.select("human_traj"))["z_true"]
    assert torch.equal(td["z"], z) and not torch.equal(td["z"], td["z_hat"])
    assert "human_traj" in trainer.policy.in_keys  # the comparison mode reads the trajectory, by design


def test_relative_loss_weighs_a_near_and_a_far_latent_alike():
    from sda.train.stage2 import LOSSES
    z = torch.tensor([[30.0, 40.0], [0.3, 0.4]])  # far humanoid (|z| = 50), near one (|z| = 0.5)
    z_hat = torch.tensor([[0.0, 40.0], [0.0, 0.4]])  # each misses the same share of its |z|^2
    assert LOSSES["relative"](z_hat, z).item() == pytest.approx(900 / 2500)
    assert LOSSES["mse"](z_hat, z).item() == pytest.approx((900 + 0.09) / 4)  # the far one is all of it


@pytest.mark.slow
def test_expert_share_collects_with_the_true_z_in_some_sub_envs_and_deploys_without_it(tmp_path, stage1_run):
    import dataclasses

    from tests.stage_runs import S2
    trainer = stage2(tmp_path, stage1_run, frames=512,  # one segment is enough to see both logged
                     stage2=dataclasses.replace(S2, expert_share=0.5, loss="relative"))
    env = trainer.make_env_factory()(seed=0)
    reset = env.reset()
    td = trainer.policy(reset.clone())
    z = trainer.agent.true_latent(td.select("human_traj"))["z_true"]
    assert torch.equal(td["z"][:2], z[:2]) and torch.equal(td["z"][2:], td["z_hat"][2:])  # 2 of 4 sub-envs
    assert not torch.equal(td["z_hat"][:2], z[:2])
    assert "human_traj" in trainer.policy.in_keys and "human_traj" not in trainer.agent.policy.in_keys
    deployed = trainer.agent.policy(reset.clone())
    assert torch.equal(deployed["z"], deployed["z_hat"])
    trainer.train()
    assert read(trainer.out_dir, "train/relative") and read(trainer.out_dir, "heldout/relative")


@pytest.mark.parametrize("change, message", [({"loss": "l1"}, "stage2.loss='l1' is invalid"),
                                             ({"expert_share": 1.0}, "stage2.expert_share=1.0 is invalid"),
                                             ({"history_inputs": ["depth"]}, "stage2.history_inputs=.'depth'. is"),
                                             ({"history_inputs": []}, "stage2.history_inputs=.. is invalid"),
                                             ({"history_inputs": ["bbox", "bbox"]}, "a non-empty list of distinct")])
def test_bad_stage2_settings_are_named(change, message):
    from sda.models.config import Stage2Config
    with pytest.raises(ValueError, match=message):
        Stage2Config(**change)


@pytest.mark.slow
def test_the_adapter_can_read_the_detector_boxes_too(tmp_path, stage1_run):
    import dataclasses

    from sda.config import EvalConfig
    from sda.eval.runner import evaluate
    from tests.stage_runs import S2, SIM
    boxes = dataclasses.replace(S2, history_inputs=["perception", "bbox"])
    trainer = stage2(tmp_path, stage1_run, frames=512, stage2=boxes)
    assert trainer.adapter.feature_dim == MODEL.perception_dim + 5  # one camera, 5 numbers per box
    env = trainer.make_env_factory()(seed=0)
    td = trainer.policy(env.reset())
    newest = td["next", "feature_history"][:, -1]  # this step's features, appended for the next step
    assert torch.equal(newest, torch.cat([td["perception"], td["bbox"].flatten(-2)], dim=-1))
    trainer.train()
    assert read(trainer.out_dir, "train/mse")
    rows, _ = evaluate(EvalConfig(agent="stage2", checkpoints=[str(trainer.out_dir)], episodes=1, num_envs=1,
                                  env=dataclasses.replace(SIM, max_steps=20), progress=False))
    assert len(rows) == 1  # loads and deploys from its checkpoint's config
    with pytest.raises(ValueError, match=r"stage2.history_inputs: checkpoint \['perception', 'bbox'\], config"):
        stage2(tmp_path, stage1_run, frames=1024).resume()  # the default adapter cannot resume this run


@pytest.mark.slow
def test_a_checkpoint_from_before_a_setting_resumes_as_its_default(tmp_path, stage1_run):
    from sda.checkpoint import Checkpoints
    trainer = stage2(tmp_path, stage1_run, frames=512)
    trainer.train()
    state = load_checkpoint(trainer.checkpoints.latest())
    del state["config"]["stage2"]["history_inputs"]  # as the code before the setting wrote it
    Checkpoints(trainer.out_dir / "checkpoints").save(state, 1024)
    again = stage2(tmp_path, stage1_run, frames=1024)
    again.resume()
    assert again.frames == 512


def test_every_reader_sees_a_setting_a_stage1_checkpoint_predates_as_its_legacy_value(tmp_path, stage1_run):
    """A checkpoint from before ``transforms.traj_window`` was trained with the window
    "current" (``LEGACY_DEFAULTS``): stage 2 on it and fine-tuning from it both read it so,
    refuse the default "previous" and accept "current"."""
    import dataclasses

    from sda.checkpoint import Checkpoints
    from sda.train.logs import RunLogger
    from sda.train.stage1 import Stage1Trainer
    from tests.stage_runs import config
    checkpoints = Checkpoints(stage1_run / "checkpoints")
    state = load_checkpoint(checkpoints.latest())
    del state["config"]["transforms"]["traj_window"]  # as the code before the setting wrote it
    checkpoints.save(state, 128)
    current = dataclasses.replace(config().transforms, traj_window="current")

    def fine_tune(**changes):
        run = tmp_path / "fine_tune"
        logger = RunLogger(run, "f", ["csv"], progress=False)
        return Stage1Trainer(config(init_from=str(stage1_run), **changes), run, logger)

    refused = r"transforms.traj_window: checkpoint 'current', config 'previous'"
    with pytest.raises(ValueError, match=refused):
        stage2(tmp_path, stage1_run)
    with pytest.raises(ValueError, match=refused):
        fine_tune()
    assert loaded_stage1_weights(stage2(tmp_path, stage1_run, transforms=current), stage1_run)
    assert fine_tune(transforms=current).frames == 0


def loaded_stage1_weights(trainer, stage1_run) -> bool:
    """Whether the stage-2 trainer's frozen policy holds exactly the stage-1 run's newest weights."""
    from sda.checkpoint import Checkpoints
    saved = load_checkpoint(Checkpoints(stage1_run / "checkpoints").latest())["model"]
    weights = trainer.stage1.modules.state_dict()
    return weights.keys() == saved.keys() and all(torch.equal(v.cpu(), saved[k]) for k, v in weights.items())


def test_a_checkpoint_from_before_cnn_precision_reads_as_float32(tmp_path, stage1_run):
    """Checkpoints written before ``model.cnn_precision`` (all the study's) were trained
    in float32, and before ``model.perception`` and ``model.core_layers`` with the small CNN
    and one recurrent layer; the precision changes no weight, so stage 2 on one runs with
    the default (auto) config and with bfloat16 alike."""
    import dataclasses

    from sda.checkpoint import Checkpoints
    checkpoints = Checkpoints(stage1_run / "checkpoints")
    state = load_checkpoint(checkpoints.latest())
    for key in ("cnn_precision", "perception", "core_layers"):
        del state["config"]["model"][key]  # as the code before each setting wrote it
    checkpoints.save(state, 128)
    model = load_checkpoint(checkpoints.latest())["config"]["model"]
    assert (model["cnn_precision"], model["perception"], model["core_layers"]) == ("float32", "small", 1)
    assert loaded_stage1_weights(stage2(tmp_path, stage1_run), stage1_run)
    bf16 = dataclasses.replace(MODEL, cnn_precision="bfloat16")
    assert loaded_stage1_weights(stage2(tmp_path / "bf16", stage1_run, model=bf16), stage1_run)


def test_stage2_refuses_a_stage2_checkpoint_as_its_stage1(tmp_path, stage1_run):
    trainer = stage2(tmp_path, stage1_run, frames=128)
    trainer.train()
    with pytest.raises(ValueError, match="is a stage-2 one"):
        stage2(tmp_path / "again", trainer.out_dir)


def test_init_from_starts_a_run_from_another_runs_weights(tmp_path, stage1_run):
    from sda.checkpoint import load_checkpoint
    from sda.train.logs import RunLogger
    from sda.train.stage1 import Stage1Trainer
    from tests.stage_runs import config
    source = load_checkpoint(next((stage1_run / "checkpoints").glob("*.pt")))["model"]
    run = tmp_path / "finetune"
    tuned = Stage1Trainer(config(init_from=str(stage1_run), transforms=dataclasses_replace_noise()), run,
                          RunLogger(run, "ft", ["csv"], progress=False))
    for key, value in tuned.agent.modules.state_dict().items():
        assert torch.equal(value, source[key]), key
    assert tuned.frames == 0 and not tuned.optim.state_dict()["state"]  # a fresh optimiser and count
    trainer = stage2(tmp_path, stage1_run, frames=128)
    trainer.train()
    again = stage2(tmp_path / "s2ft", "", init_from=str(trainer.out_dir))
    for a, b in zip(trainer.adapter.state_dict().values(), again.adapter.state_dict().values()):
        assert torch.equal(a, b)
    with pytest.raises(ValueError, match="init_from=.*needs a stage-2 checkpoint"):
        stage2(tmp_path / "bad", "", init_from=str(stage1_run))


def dataclasses_replace_noise():
    """The stage-1 test transforms with the paper's noise types switched on (fine-tuning)."""
    import dataclasses

    from tests.stage_runs import CONFIG
    return dataclasses.replace(CONFIG.transforms, depth_noise=1.0, bbox_noise=0.05, action_noise=0.1)


def test_evaluation_applies_and_records_noise_overrides(tmp_path, stage1_run):
    from sda.config import EvalConfig, NoiseOverrides
    from sda.eval.runner import evaluate
    from sda.models.loading import load_agent
    from sda.sim.config import make_config
    sim = make_config(split="test", max_steps=30)
    loaded = load_agent(stage1_run, "stage1", sim, transform_overrides={"depth_noise": 1.0})
    assert loaded.transforms.depth_noise == 1.0
    names = [type(t).__name__ for t in loaded.make_env(sim, 1).transform]
    assert "RedwoodDepthNoise" in names
    cfg = EvalConfig(agent="stage1", checkpoints=[str(stage1_run)], env=sim, episodes=2, num_envs=2,
                     transforms=NoiseOverrides(bbox_noise=0.05), progress=False)
    _, summary = evaluate(cfg)
    assert summary["transform_overrides"] == {"bbox_noise": 0.05}
    with pytest.raises(ValueError, match="apply to trained agents"):
        evaluate(EvalConfig(agent="heuristic", transforms=NoiseOverrides(depth_noise=1.0)))


def test_stage2_adapts_an_hgps_latent_and_deploys_without_hgps(tmp_path):
    """The paper's hGPS_A row: hGPS encoded into z, so the adapter can regress it."""
    from sda.models.config import PRIVILEGED_KEYS, ModelConfig
    from sda.train.logs import RunLogger
    from sda.train.stage1 import Stage1Trainer
    from tests.stage_runs import MODEL, config
    model = ModelConfig(**{**MODEL.__dict__, "privileged": "hgps_latent"})
    run = tmp_path / "s1"
    Stage1Trainer(config(model=model), run, RunLogger(run, "s1", ["csv"], progress=False)).train()
    trainer = stage2(tmp_path, run, model=model, frames=128)
    assert trainer.agent.true_latent.in_keys == ["hgps"]
    assert not set(trainer.policy.in_keys) & set(PRIVILEGED_KEYS)
    trainer.train()
    assert len(read(trainer.out_dir, "train/mse")) == 2


def test_the_stage2_policy_acts_as_with_the_recurrent_module_it_replaces(tmp_path, stage1_run):
    """The stage-2 policy runs the stage-1 core's one-step form (sda.models.collection
    .recurrent_step): over a rollout with episode resets, the same actions as that chain
    with TorchRL's LSTMModule in its place."""
    from tensordict.nn import ProbabilisticTensorDictSequential, TensorDictSequential
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    trainer = stage2(tmp_path, stage1_run)
    one_step = trainer.agent.policy
    chain = list(one_step.module[0].module)
    reference = ProbabilisticTensorDictSequential(TensorDictSequential(*chain[:-1], trainer.stage1.core),
                                                  trainer.stage1.policy_head)
    actions = []
    for policy in (one_step, reference):
        env = trainer.make_env_factory()(seed=0)
        with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
            actions.append(env.rollout(40, policy, break_when_any_done=False)["action"])
        env.close()
    torch.testing.assert_close(actions[0], actions[1], rtol=0, atol=1e-6)


def test_every_stage2_batch_logs_where_its_update_went(tmp_path, stage1_run):
    """Stage 2 logs the phases stage 1 does (collect = simulate + infer + plumbing) and its
    update's own sections: the true latent, the replay buffer and the adapter."""
    import numpy as np

    from sda.eval.plots import read_curve
    trainer = stage2(tmp_path, stage1_run, frames=128)
    trainer.train()
    run = tmp_path / "stage2"
    phases = {k: read_curve(run, f"time/{k}_ms")[1] for k in ("collect", "simulate", "infer", "plumbing", "update")}
    assert all(len(v) == 2 and (v > 0).all() for v in phases.values()), phases
    np.testing.assert_allclose(phases["simulate"] + phases["infer"] + phases["plumbing"], phases["collect"],
                               rtol=1e-6)
    sections = {k: read_curve(run, f"time/update_{k}_ms")[1] for k in ("true_latent", "buffer", "adapter")}
    assert all(len(v) == 2 and (v > 0).all() for v in sections.values()), sections
    assert (sum(sections.values()) < phases["update"]).all()
