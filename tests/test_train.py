"""The stage-1 trainer in process: gradients, checkpoints and their failure modes."""

from pathlib import Path

import numpy as np
import pytest
import torch

from sda.checkpoint import Checkpoints, load_checkpoint
from sda.config import PPOConfig
from sda.models.config import ModelConfig
from sda.sim.config import make_config
from sda.train.distributed import Ranks
from sda.train.logs import RunLogger
from sda.train.stage1 import Stage1Trainer, next_values
from tests.stage_runs import config

SMALL_MODEL = dict(hidden_size=16, cnn_channels=4, perception_dim=16, traj_hidden=32, latent_dim=8)


def trainer(tmp_path: Path, frames=128, model=None, ranks=Ranks(), checkpoint_every=64, **changes) -> Stage1Trainer:
    cfg = config(total_frames=frames, checkpoint_every=checkpoint_every, env=make_config(max_steps=40),
                 model=model or ModelConfig(**SMALL_MODEL), **changes)
    return Stage1Trainer(cfg, tmp_path, RunLogger(tmp_path, "t", ["csv"], progress=False), ranks)


def test_one_trunk_pass_gives_the_gradients_of_separate_actor_critic_and_proximity_passes(tmp_path):
    """``minibatch_loss`` runs the trunk once and feeds its "embed" to PPO's heads and the
    proximity heads. Reference: TorchRL's usual layout, where the actor, the critic and
    the proximity loss each run the whole network; the gradients must be the same."""
    from torchrl.modules import set_recurrent_mode
    from torchrl.objectives import ClipPPOLoss

    from sda.models.policy import proximity_loss
    model = ModelConfig(**SMALL_MODEL, privileged="none", proximity=True, cnn_precision="float32")  # exact sums
    t = trainer(tmp_path, model=model)
    collector = t.make_collector()
    data = next(iter(collector))
    collector.shutdown()
    with torch.no_grad():
        data["next", "state_value"] = next_values(data, t.agent.critic)
        t.gae(data)
    assert "embed" not in data.keys()  # collection keeps no trunk output: the heads read the trunk's
    calls = []
    t.agent.modules["inputs"].perception.cnn.register_forward_hook(lambda *args: calls.append(1))
    params = list(t.agent.modules.parameters())
    torch.manual_seed(0)  # the same samples for the entropy of the TanhNormal (a Monte Carlo estimate)
    total, out = t.minibatch_loss(data)
    assert len(calls) == 1 and "loss_proximity" in out.keys()
    grads = torch.autograd.grad(total, params, allow_unused=True)

    algo = t.algo
    reference = ClipPPOLoss(t.agent.actor, t.agent.critic, clip_epsilon=algo.clip_epsilon,
                            entropy_coeff=algo.entropy_coef, critic_coeff=algo.critic_coef, loss_critic_type="l2",
                            normalize_advantage=True)
    torch.manual_seed(0)
    with set_recurrent_mode(True):
        ref = reference(data)
        ref_total = (ref["loss_objective"] + ref["loss_critic"] + ref["loss_entropy"]
                     + model.proximity_coef * proximity_loss(t.agent, t.agent.common(data.clone(False)),
                                                             t.sim.follow_min, t.sim.follow_max))
    assert len(calls) == 4  # the reference ran the trunk three times
    ref_grads = torch.autograd.grad(ref_total, params, allow_unused=True)
    torch.testing.assert_close(total, ref_total)
    cnn = params.index(t.agent.modules["inputs"].perception.cnn[0].weight)
    assert grads[cnn].abs().sum() > 0
    for grad, ref_grad in zip(grads, ref_grads, strict=True):
        assert (grad is None) == (ref_grad is None)
        if grad is not None:
            torch.testing.assert_close(grad, ref_grad, atol=1e-6, rtol=1e-4)


def test_advantages_from_collected_values_equal_a_second_pass_of_the_critic(tmp_path):
    """GAE reads the values the collector's policy wrote; TorchRL's GAE re-running the
    recurrent critic over the batch (and its next observations) is the reference. The
    batches hold truncated episodes (max_steps 40 < 64 steps) and follow a weight update."""
    from torchrl.modules import set_recurrent_mode
    from torchrl.objectives.value import GAE
    t = trainer(tmp_path, frames=256, checkpoint_every=256, algo=PPOConfig(num_envs=4, rollout_steps=64))
    reference = GAE(gamma=t.algo.gamma, lmbda=t.algo.lmbda, value_network=t.agent.critic, average_gae=False,
                    deactivate_vmap=True)
    collector = t.make_collector()
    batches = iter(collector)
    try:
        for _ in range(2):
            data = next(batches)
            assert data["next", "truncated"].any() and not data["next", "done"][:, -1].all()
            with torch.no_grad(), set_recurrent_mode(True):
                expected = reference(data.exclude("state_value"))
            with torch.no_grad():
                data["next", "state_value"] = next_values(data, t.agent.critic)
                t.gae(data)
            torch.testing.assert_close(data["state_value"], expected["state_value"], atol=1e-6, rtol=1e-5)
            torch.testing.assert_close(data["advantage"], expected["advantage"], atol=1e-6, rtol=1e-5)
            torch.testing.assert_close(data["value_target"], expected["value_target"], atol=1e-6, rtol=1e-5)
            with torch.no_grad():
                for p in t.agent.modules.parameters():
                    p.add_(0.05 * torch.randn_like(p))
            collector.update_policy_weights_()
    finally:
        collector.shutdown()


def test_checkpoints_round_trip_and_resume_restores_everything(tmp_path):
    t = trainer(tmp_path, frames=128)
    t.train()
    assert [p.name for p in t.checkpoints.all()] == ["ckpt_000000000064.pt", "ckpt_000000000128.pt"]
    state = load_checkpoint(t.checkpoints.latest())
    assert state["frames"] == 128 and state["segment"] == 2
    fresh = trainer(tmp_path, frames=128)
    fresh.resume()
    for a, b in zip(t.agent.modules.state_dict().values(), fresh.agent.modules.state_dict().values()):
        torch.testing.assert_close(a, b)
    assert fresh.frames == 128 and fresh.optim.state_dict()["state"]


def test_the_cnn_runs_channels_last_only_under_autograd():
    """The faster CPU backward: under autograd the CNN's activations are channels-last;
    without it (collection, evaluation) the output is bit-for-bit that of the default
    layout, and the weights and their gradients stay contiguous (distributed sends)."""
    from sda.models.encoders import PerceptionEncoder
    torch.manual_seed(0)
    encoder = PerceptionEncoder(cameras=1, height=24, width=32, channels=8, out_dim=16, boxes=5, precision="float32")
    depth, bbox = torch.rand(6, 1, 24, 32), torch.rand(6, 1, 5)
    layouts = []
    encoder.cnn[2].register_forward_hook(lambda m, i, out: layouts.append(
        out.is_contiguous(memory_format=torch.channels_last) and not out.is_contiguous()))
    with torch.no_grad():
        plain = encoder(depth, bbox)
        conv, rest = encoder.cnn[0], encoder.cnn[1:]
        reference = encoder.head(torch.cat([rest(conv._conv_forward(depth, conv.weight, conv.bias)),
                                            bbox.flatten(1)], dim=-1))
    encoder(depth, bbox).sum().backward()
    assert layouts == [False, False, True]  # no grad (twice), then under autograd
    assert torch.equal(plain, reference)  # the hook-free path, exactly
    assert all(p.is_contiguous() and p.grad.is_contiguous() for p in encoder.parameters())


def test_bfloat16_cnn_precision_keeps_float32_weights_and_features():
    """model.cnn_precision=bfloat16: the same weights give features within bfloat16's
    rounding of the float32 ones, returned as float32, and the gradients reach the
    float32 weights; a name outside the table is refused by the config."""
    from sda.models.encoders import PerceptionEncoder
    torch.manual_seed(0)
    exact = PerceptionEncoder(cameras=2, height=24, width=32, channels=8, out_dim=16, boxes=5, precision="float32")
    fast = PerceptionEncoder(cameras=2, height=24, width=32, channels=8, out_dim=16, boxes=5, precision="bfloat16")
    fast.load_state_dict(exact.state_dict())
    depth, bbox = torch.rand(6, 2, 24, 32), torch.rand(6, 2, 5)
    reference, features = exact(depth, bbox), fast(depth, bbox)
    assert features.dtype == torch.float32 and features.shape == reference.shape == (6, 16)
    assert not torch.equal(features, reference)  # bfloat16 arithmetic did run
    torch.testing.assert_close(features, reference, rtol=0.05, atol=0.02)
    features.sum().backward()
    assert all(p.dtype == torch.float32 and p.grad is not None and p.grad.dtype == torch.float32
               for p in fast.parameters())
    with pytest.raises(ValueError, match="model.cnn_precision"):
        ModelConfig(cnn_precision="float16")


def test_incompatible_or_broken_checkpoints_give_clear_errors(tmp_path):
    trainer(tmp_path, frames=64).train()
    other = ModelConfig(**{**SMALL_MODEL, "traj_encoder": "transformer"})
    with pytest.raises(ValueError, match="model.traj_encoder: checkpoint 'mlp', config 'transformer'"):
        trainer(tmp_path, model=other).resume()
    broken = tmp_path / "checkpoints" / "ckpt_000000099999.pt"
    broken.write_bytes(b"not a checkpoint")
    fallback = trainer(tmp_path)
    fallback.resume()  # past the broken newest one, to the previous kept checkpoint
    assert fallback.frames == 64
    (tmp_path / "checkpoints" / "ckpt_000000000064.pt").unlink()
    with pytest.raises(ValueError, match="not a readable SDA checkpoint"):
        trainer(tmp_path).resume()
    with pytest.raises(FileNotFoundError, match="does not exist"):
        load_checkpoint(tmp_path / "nothing.pt")


def test_nan_loss_stops_with_a_message_and_keeps_the_last_checkpoint(tmp_path, monkeypatch):
    t = trainer(tmp_path, frames=128)
    real = t.loss.forward
    calls = {"n": 0}

    def poisoned(batch):
        out = real(batch)
        calls["n"] += 1
        if t.frames >= 64:  # after the first segment's checkpoint
            out["loss_objective"] = out["loss_objective"] * float("nan")
        return out

    monkeypatch.setattr(t.loss, "forward", poisoned)
    with pytest.raises(FloatingPointError, match="ckpt_000000000064.pt"):
        t.train()
    assert [p.name for p in Checkpoints(tmp_path / "checkpoints").all()] == ["ckpt_000000000064.pt"]
    load_checkpoint(tmp_path / "checkpoints" / "ckpt_000000000064.pt")


def test_bad_algo_config():
    with pytest.raises(ValueError, match="algo.minibatches=3"):
        PPOConfig(num_envs=4, minibatches=3)


def read_curve(run: Path, name: str) -> list[tuple[int, float]]:
    rows = (run / "csv" / "scalars" / f"{name}.csv").read_text().splitlines()
    return [(int(float(r.split(",")[0])), float(r.split(",")[1])) for r in rows]


def test_anneal_lr_decays_the_learning_rate_linearly(tmp_path):
    t = trainer(tmp_path, frames=128, algo=PPOConfig(num_envs=4, rollout_steps=16, anneal_lr=True))
    t.train()
    lr = PPOConfig.lr
    assert read_curve(tmp_path, "train/lr") == [(64, pytest.approx(lr)), (128, pytest.approx(lr / 2))]


def test_proximity_heads_train_inside_the_ppo_update(tmp_path):
    model = ModelConfig(**SMALL_MODEL, proximity=True)
    t = trainer(tmp_path, frames=64, model=model)
    before = t.agent.modules["proximity"].risk.weight.clone()
    t.train()
    assert read_curve(tmp_path, "train/loss_proximity")[0][1] > 0
    assert not torch.equal(before, t.agent.modules["proximity"].risk.weight)


@pytest.mark.slow
def test_two_collector_workers_train_and_resume_on_the_same_curve(tmp_path):
    algo = PPOConfig(num_envs=2, workers=2, collector="multi_sync", rollout_steps=16)
    whole = trainer(tmp_path / "whole", frames=128, algo=algo)
    whole.train()
    cut = trainer(tmp_path / "cut", frames=64, algo=algo)
    cut.train()
    resumed = trainer(tmp_path / "cut", frames=128, algo=algo)
    resumed.resume()
    resumed.train()
    assert read_curve(tmp_path / "cut", "train/loss_objective") == read_curve(tmp_path / "whole",
                                                                             "train/loss_objective")
    with pytest.raises(ValueError, match="algo.collector=multi_sync"):
        PPOConfig(workers=2)


def test_typed_config_names_wrong_types_and_ranges():
    from sda.config import TrainConfig
    with pytest.raises(TypeError, match=r"env.n_humans='2' has the wrong type: expected int"):
        make_config(n_humans="2")
    with pytest.raises(TypeError, match="env.max_steps=2.5 has the wrong type"):
        make_config(max_steps=2.5)
    with pytest.raises(ValueError, match=r"algo.gamma=2.0 is invalid: must be in \(0, 1\]"):
        PPOConfig(gamma=2.0)
    with pytest.raises(ValueError, match="env.reward.collision=-10.0 is invalid"):
        make_config(reward={"collision": -10.0})
    with pytest.raises(ValueError, match="total_frames=-5 is invalid"):
        TrainConfig(total_frames=-5)
    with pytest.raises(ValueError, match=r"total_frames=1 is invalid: at least one batch of 2048 frames \(algo"):
        TrainConfig(total_frames=1)
    with pytest.raises(ValueError, match="checkpoint_every=0 is invalid"):
        TrainConfig(checkpoint_every=0)
    with pytest.raises(ValueError, match="seed=-1 is invalid"):
        TrainConfig(seed=-1)
    with pytest.raises(ValueError, match="stage=2 needs stage1_checkpoint"):
        TrainConfig(stage=2)


def test_checkpoints_store_the_config_that_was_built(tmp_path):
    t = trainer(tmp_path, frames=64)
    t.train()
    saved = load_checkpoint(t.checkpoints.latest())["config"]
    assert saved == t.cfg.to_dict()
    assert saved["transforms"]["traj_length"] == 5 and saved["env"]["max_steps"] == 40


# (AMX tiles, AVX512-BF16, oneDNN bfloat16, torch's CPU capability) of each CPU class, faked
FAKE_CPUS = {"AVX2": (False, False, False, "AVX2"), "AVX512": (False, False, False, "AVX512"),
             "AVX512-BF16": (False, True, True, "AVX512"), "AMX": (True, True, True, "AVX512")}


@pytest.mark.parametrize("cpu, isa, override, expected", [
    ("AVX2", "ALL", "", None), ("AVX512", "ALL", "", None), ("AVX512-BF16", "ALL", "", torch.bfloat16),
    ("AMX", "ALL", "", torch.bfloat16), ("AMX", "AVX512_CORE_AMX", "", torch.bfloat16),
    ("AVX512-BF16", "AVX512_CORE_BF16", "", torch.bfloat16), ("AVX512-BF16", "AVX512_CORE", "", None),
    ("AMX", "AVX2", "", None), ("AVX2", "ALL", "bfloat16", torch.bfloat16), ("AMX", "ALL", "float32", None)])
def test_auto_precision_is_bfloat16_only_where_it_is_native_whatever_this_machine_is(monkeypatch, cpu, isa,
                                                                                   override, expected):
    """model.cnn_precision=auto on a faked CPU of each class: bfloat16 with AMX or
    AVX512-BF16 that oneDNN may use (ONEDNN_MAX_CPU_ISA below them rules it out), float32
    on AVX2 and plain AVX512; SDA_AUTO_PRECISION overrides the choice."""
    from sda.models import encoders
    amx, avx512_bf16, bf16, capability = FAKE_CPUS[cpu]
    monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: amx)
    monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: avx512_bf16)
    monkeypatch.setattr(torch.ops.mkldnn, "_is_mkldnn_bf16_supported", lambda: bf16)
    monkeypatch.setattr(torch.backends.cpu, "get_cpu_capability", lambda: capability)
    monkeypatch.setenv("ONEDNN_MAX_CPU_ISA", isa)
    monkeypatch.setenv(encoders.AUTO_OVERRIDE, override)
    encoders.auto_bfloat16.cache_clear()
    try:
        assert encoders.compute_dtype("auto", torch.device("cpu")) == expected
        assert encoders.compute_dtype("float32", torch.device("cpu")) is None
        assert encoders.compute_dtype("bfloat16", torch.device("cpu")) == torch.bfloat16
    finally:
        encoders.auto_bfloat16.cache_clear()
    assert ModelConfig().cnn_precision == "auto"


@pytest.mark.parametrize("available, supported, expected", [(True, True, torch.bfloat16), (True, False, None),
                                                             (False, False, None)])
def test_auto_precision_on_a_faked_cuda_device(monkeypatch, available, supported, expected):
    """On CUDA, auto is bfloat16 where the GPU supports it, float32 where it does not."""
    from sda.models import encoders
    monkeypatch.setattr(torch.cuda, "is_available", lambda: available)
    monkeypatch.setattr(torch.cuda, "is_bf16_supported", lambda *args, **kwargs: supported)
    monkeypatch.delenv(encoders.AUTO_OVERRIDE, raising=False)
    encoders.auto_bfloat16.cache_clear()
    try:
        assert encoders.compute_dtype("auto", torch.device("cuda")) == expected
    finally:
        encoders.auto_bfloat16.cache_clear()


def test_a_misspelt_precision_override_is_refused_by_name(monkeypatch):
    from sda.models import encoders
    monkeypatch.setenv(encoders.AUTO_OVERRIDE, "bf16")
    encoders.auto_bfloat16.cache_clear()
    try:
        with pytest.raises(ValueError, match="SDA_AUTO_PRECISION='bf16'"):
            encoders.compute_dtype("auto", torch.device("cpu"))
    finally:
        encoders.auto_bfloat16.cache_clear()


def test_a_resumed_run_keeps_its_wandb_run_and_the_config_decides_the_mode(tmp_path, monkeypatch):
    """wandb offline: the run id is kept in the run directory, so a second logger there (a
    resume) continues the same wandb run; WANDB_MODE only fills in an unset mode."""
    from sda.train.logs import WANDB_ID_FILE, RunLogger
    monkeypatch.setenv("WANDB_MODE", "disabled")  # the config's "offline" must win
    first = RunLogger(tmp_path, "w", ["csv", "wandb"], wandb_mode="offline", progress=False, group="g", tags=["t"])
    run = first.loggers[1].experiment
    first_id, first_mode = run.id, run.settings.mode
    first.log({"x": 1.0}, 64)
    first.close()
    again = RunLogger(tmp_path, "w", ["csv", "wandb"], wandb_mode="offline", progress=False, group="g")
    assert again.loggers[1].experiment.id == first_id == (tmp_path / WANDB_ID_FILE).read_text().strip()
    assert first_mode == "offline" and run.group == "g" and list(run.tags) == ["t"]
    again.close()
    unset = RunLogger(tmp_path / "unset", "w", ["csv", "wandb"], wandb_mode="", progress=False)
    assert unset.loggers[1].experiment.settings.mode == "disabled"  # the environment fills it in
    unset.close()


def test_tensorboard_writes_event_files(tmp_path):
    from sda.train.logs import RunLogger
    logger = RunLogger(tmp_path, "tb", ["csv", "tensorboard"], progress=False)
    logger.log({"train/loss": 0.5}, 64)
    logger.close()
    assert list((tmp_path / "tensorboard").rglob("events.out.tfevents.*"))


def test_eval_every_logs_held_out_episode_metrics_at_the_checkpoints_that_cross_it(tmp_path):
    t = trainer(tmp_path, frames=256, eval_every=128, eval_episodes=2, eval_video_steps=12)  # checkpoints every 64
    t.train()
    for name in ("S", "SPS", "F", "CR", "ES", "first_encounter_step"):
        steps = [int(float(r.split(",")[0])) for r in
                 (tmp_path / "csv" / "scalars" / "heldout" / f"{name}.csv").read_text().splitlines()]
        assert steps == [128, 256], name
    cost = (tmp_path / "csv" / "scalars" / "time" / "eval_s.csv").read_text().splitlines()
    assert len(cost) == 2 and all(float(r.split(",")[1]) > 0 for r in cost)
    s = [float(r.split(",")[1]) for r in (tmp_path / "csv" / "scalars" / "heldout" / "S.csv").read_text().splitlines()]
    assert all(0.0 <= v <= 1.0 for v in s)
    videos = sorted(p.name for p in (tmp_path / "videos").iterdir())
    assert videos == ["heldout_episode0_000000000128.gif", "heldout_episode0_000000000256.gif"]
    import imageio.v2 as imageio
    assert len(imageio.mimread(tmp_path / "videos" / videos[0])) == 4  # steps 0, 5, 10 and the 12th


def test_every_batch_logs_where_its_time_went(tmp_path):
    """The trainer's own phase times (sda.train.timing): per batch, collect = simulate +
    infer + plumbing, each positive, and update, of which the advantages, loss, backward
    and optimiser sections are parts; the timing hooks are gone after the loop;
    and the policy's statistics (action scale, |action|, advantage and target spread)."""
    from sda.eval.plots import read_curve
    t = trainer(tmp_path, frames=128)
    t.train()
    phases = {k: read_curve(tmp_path, f"time/{k}_ms")[1] for k in ("collect", "simulate", "infer", "plumbing",
                                                                   "update")}
    assert all(len(v) == 2 and (v > 0).all() for v in phases.values()), phases
    np.testing.assert_allclose(phases["simulate"] + phases["infer"] + phases["plumbing"], phases["collect"],
                               rtol=1e-6)
    sections = {k: read_curve(tmp_path, f"time/update_{k}_ms")[1] for k in ("advantages", "loss", "backward",
                                                                           "optimiser")}
    assert all(len(v) == 2 and (v > 0).all() for v in sections.values()), sections
    assert (sum(sections.values()) < phases["update"]).all()  # the sections are parts of the update
    assert not t.policy._forward_hooks and not t.policy._forward_pre_hooks
    for key in ("action_scale", "action_abs", "action_loc_std", "advantage_std", "value_target_std"):
        assert (read_curve(tmp_path, f"train/{key}")[1] > 0).all(), key


def test_the_action_loc_spread_is_zero_for_a_policy_that_ignores_what_it_sees():
    """``train/action_loc_std``: the deterministic action's spread over a batch, per action
    dimension, averaged: 0 for one fixed action, the dims' std otherwise."""
    import torch
    from tensordict import TensorDict

    from sda.train.stage1 import policy_stats

    def batch(loc):
        n = loc.shape[0]
        return TensorDict({"loc": loc, "scale": torch.ones(n, 2), "action": torch.zeros(n, 2),
                           "advantage": torch.arange(n, dtype=torch.float32), "value_target": torch.ones(n)}, [n])
    assert policy_stats(batch(torch.tensor([[0.6, 0.9]]).repeat(8, 1)))["train/action_loc_std"] == 0.0
    varying = torch.tensor([[0.0, 1.0], [2.0, 1.0], [0.0, 3.0], [2.0, 3.0]])
    assert policy_stats(batch(varying))["train/action_loc_std"] == pytest.approx(float(np.std([0, 2, 0, 2], ddof=1)))
