import pytest
import torch
from tensordict import TensorDict
from torchrl.modules import set_recurrent_mode

from sda.models.config import ModelConfig, ObsShape
from sda.models.policy import build_agent

OBS = ObsShape(cameras=2, height=24, width=32, traj_length=20)


def fake_batch(batch=(3,), obs=OBS):
    return TensorDict({
        "depth": torch.rand(*batch, obs.cameras, obs.height, obs.width),
        "bbox": torch.rand(*batch, obs.cameras, 5),
        "prev_action": torch.zeros(*batch, 2),
        "human_traj": torch.rand(*batch, 2 * obs.traj_length) * 10,
        "hgps": torch.rand(*batch, 2),
        "is_init": torch.ones(*batch, 1, dtype=torch.bool),
    }, batch_size=batch)


@pytest.mark.parametrize("privileged", ["none", "hgps", "traj", "hgps_traj", "hgps_latent", "hgps_traj_latent"])
@pytest.mark.parametrize("encoder", ["mlp", "transformer"])
def test_agent_shapes_for_every_privileged_input(privileged, encoder):
    agent = build_agent(ModelConfig(privileged=privileged, traj_encoder=encoder, proximity=True), OBS)
    td = agent.actor(fake_batch())
    assert td["action"].shape == (3, 2) and td["action"].abs().max() <= 1
    assert td["embed"].shape == (3, 256)
    assert ("z" in td.keys()) == (privileged not in ("none", "hgps"))
    if "z" in td.keys():
        assert td["z"].shape == (3, 128)
    assert agent.critic(fake_batch())["state_value"].shape == (3, 1)
    assert agent.proximity(agent.common(fake_batch()))["compass"].shape == (3, 2)


@pytest.mark.parametrize("length", [1, 5, 20, 50])
def test_trajectory_lengths(length):
    obs = ObsShape(1, 24, 32, length)
    agent = build_agent(ModelConfig(), obs)
    assert agent.actor(fake_batch(obs=obs))["z"].shape == (3, 128)


def test_recurrent_mode_runs_sequences_and_resets_at_episode_starts():
    agent = build_agent(ModelConfig(core="gru", hidden_size=16, cnn_channels=4, perception_dim=8),
                        ObsShape(1, 24, 32, 5))
    seq = fake_batch((2, 6), ObsShape(1, 24, 32, 5))
    seq["is_init"][:] = False
    seq["is_init"][:, 0] = True
    seq["is_init"][1, 3] = True  # the second sequence holds two episodes
    seq.set("recurrent_state", torch.zeros(2, 6, 1, 16))
    with set_recurrent_mode(True):
        out = agent.common(seq.clone())
    # The second episode of sequence 1 equals that episode run on its own.
    alone = seq[1:, 3:].clone()
    with set_recurrent_mode(True):
        ref = agent.common(alone)
    torch.testing.assert_close(out["embed"][1, 3:], ref["embed"][0])


def test_the_habitat_preset_builds_habitat_s_network():
    """model=habitat: a GroupNorm ResNet-18 (17 convolutions in the stem and four stages of
    two basic blocks, three 1x1 shortcuts) compressed to ~2,048 features, and a 2-layer LSTM
    of 512 whose state carries both layers from step to step."""
    from pathlib import Path

    from hydra import compose, initialize_config_dir

    from sda.config import register_configs, train_config
    from sda.models.encoders import ResNet18Encoder

    register_configs()
    with initialize_config_dir(config_dir=str(Path(__file__).resolve().parents[1] / "conf"), version_base=None):
        cfg = train_config(compose("config", overrides=["+exp=traj20", "model=habitat", "algo=habitat"]))
    assert (cfg.model.privileged, cfg.algo.epochs, cfg.algo.num_envs) == ("traj", 1, 24)
    obs = ObsShape(1, 24, 32, 20)
    agent = build_agent(cfg.model, obs)
    encoder = agent.modules["inputs"].perception
    assert isinstance(encoder, ResNet18Encoder)
    convs = [m for m in encoder.cnn[0].modules() if isinstance(m, torch.nn.Conv2d)]
    assert sum(m.kernel_size != (1, 1) for m in convs) == 17 and len(convs) == 20
    assert encoder.cnn[1].out_channels == 2048  # 32x24 leaves one cell: 2,048 channels of it
    assert agent.core.lstm.num_layers == 2 and agent.core.lstm.hidden_size == 512
    td = agent.actor(fake_batch(obs=obs))
    assert td["embed"].shape == (3, 512) and td["next", "recurrent_state_h"].shape == (3, 2, 512)
    step = fake_batch(obs=obs)
    step["is_init"][:] = False
    for key in ("recurrent_state_h", "recurrent_state_c"):
        step[key] = td["next", key]
    assert not torch.equal(agent.actor(step)["embed"], td["embed"])  # the state carried over changes the output


def test_bad_model_config():
    with pytest.raises(ValueError, match="perception"):
        ModelConfig(perception="resnet50").validate()
    with pytest.raises(ValueError, match="core_layers"):
        ModelConfig(core_layers=0).validate()
    with pytest.raises(ValueError, match="traj_encoder"):
        build_agent(ModelConfig(traj_encoder="cnn"), OBS)
    with pytest.raises(ValueError, match="traj_length"):
        build_agent(ModelConfig(privileged="traj"), ObsShape(1, 24, 32, 0))


# --------------------------------------------------- no privileged input in stage 2
def _exp_rows():
    from pathlib import Path
    return sorted(p.stem for p in (Path(__file__).resolve().parents[1] / "conf" / "exp").glob("*.yaml"))


@pytest.mark.parametrize("row", _exp_rows())
def test_a_stage2_agent_reads_no_privileged_key_for_any_exp_row(row):
    """Every conf/exp row either gives a stage-2 policy whose inputs hold no privileged
    key, or refuses to build one, naming why."""
    from pathlib import Path

    from hydra import compose, initialize_config_dir

    from sda.config import register_configs, train_config
    from sda.models.config import PRIVILEGED_KEYS, ObsShape
    from sda.models.stage2 import build_adapter, build_stage2_agent

    register_configs()
    with initialize_config_dir(config_dir=str(Path(__file__).resolve().parents[1] / "conf"), version_base=None):
        cfg = train_config(compose("config", overrides=[f"+exp={row}"]))
    obs = ObsShape(1, cfg.env.depth_height, cfg.env.depth_width, cfg.transforms.traj_length)
    stage1 = build_agent(cfg.model, obs)
    adapter = build_adapter(cfg.model, cfg.stage2, obs)
    if not cfg.model.latent_inputs:
        with pytest.raises(ValueError, match="trajectory latent"):
            build_stage2_agent(stage1, adapter)
        return
    if "hgps" in cfg.model.privileged_inputs:
        with pytest.raises(ValueError, match=r"reads the privileged input\(s\) \['hgps'\]"):
            build_stage2_agent(stage1, adapter)
        return
    policy = build_stage2_agent(stage1, adapter).policy
    assert not set(policy.in_keys) & set(PRIVILEGED_KEYS), policy.in_keys
    assert {"depth", "bbox", "prev_action", "action_history"} <= set(policy.in_keys)


@pytest.mark.parametrize("row", _exp_rows())
def test_the_shapes_computed_from_the_config_are_those_of_the_built_env(row):
    """load_agent builds no simulator: the shapes it computes from the configs must be the
    specs of the env those configs build, for every row (and with three cameras)."""
    import dataclasses
    from pathlib import Path

    from hydra import compose, initialize_config_dir

    from sda.config import register_configs, train_config
    from sda.models.config import ObsShape
    from sda.models.loading import env_shapes
    from sda.transforms.stack import make_env

    register_configs()
    with initialize_config_dir(config_dir=str(Path(__file__).resolve().parents[1] / "conf"), version_base=None):
        cfg = train_config(compose("config", overrides=[f"+exp={row}"]))
    for sim in (cfg.env, dataclasses.replace(cfg.env, cameras=["arm", "stereo_left", "stereo_right"])):
        env = make_env(1, sim, cfg.transforms)
        try:
            assert env_shapes(sim, cfg.transforms) == ObsShape.from_specs(env.observation_spec, env.action_spec)
        finally:
            env.close()


def test_the_box_image_lights_exactly_the_pixels_the_box_was_taken_from():
    """model.detector=box_image (Habitat's filled-box channel): a box computed from a
    hand-made hit mask gives back that mask's bounding rectangle, pixel for pixel; an
    invisible box gives an empty image."""
    from sda.models.encoders import box_image
    from sda.sim.raycast import HIT_HUMANOID
    from sda.transforms.detector import target_bbox
    hit = torch.zeros(2, 24, 32, dtype=torch.uint8)
    hit[0, 5:9, 10:21] = HIT_HUMANOID  # the target humanoid's pixels
    hit[0, 7, 25] = HIT_HUMANOID  # one more pixel widens the box to column 25
    hit[1, 3, 3] = HIT_HUMANOID + 1  # another humanoid: not the target
    boxes = target_bbox(hit)
    image = box_image(boxes, 24, 32)
    expected = torch.zeros(2, 24, 32)
    expected[0, 5:9, 10:26] = 1.0
    assert torch.equal(image, expected)


def test_habitat_detector_and_action_head_build_and_give_their_distributions():
    """model.detector=box_image stacks one box image per camera with the depth (twice the
    CNN's input channels, no box numbers at the head); model.action_dist=habitat is a
    Normal with tanh on the mean and a state-independent scale near 1 at the start."""
    from torchrl.modules import IndependentNormal
    agent = build_agent(ModelConfig(privileged="none", detector="box_image", action_dist="habitat"), OBS)
    perception = agent.inputs.module.perception
    assert perception.cnn[0].in_channels == 2 * OBS.cameras
    td = agent.actor(fake_batch())
    assert td["loc"].abs().max() < 1 and td["scale"].shape == (3, 2)
    assert torch.allclose(td["scale"], td["scale"][:1].expand(3, 2))  # the same for every state
    assert torch.allclose(td["scale"], torch.ones(3, 2), atol=0.05)  # log-std initialised at 0
    assert isinstance(agent.policy_head.get_dist(td), IndependentNormal)
    with pytest.raises(ValueError, match="model.detector"):
        ModelConfig(detector="mask")
    with pytest.raises(ValueError, match="model.action_dist"):
        ModelConfig(action_dist="beta")


def test_checkpoints_from_before_the_detector_and_action_settings_load_as_they_were_trained():
    from sda.checkpoint import LEGACY_DEFAULTS
    assert LEGACY_DEFAULTS["model"]["detector"] == "boxes" == ModelConfig().detector
    assert LEGACY_DEFAULTS["model"]["action_dist"] == "tanh_normal" == ModelConfig().action_dist


def _carried_state(agent, td: TensorDict) -> TensorDict:
    """``td`` with a random recurrent state of the agent's core, and two steps starting an episode."""
    td = td.clone()
    td["is_init"][:] = False
    td["is_init"][:2] = True
    rnn = getattr(agent.core, "lstm", None) or agent.core.gru
    for key in agent.core.in_keys[1:-1]:
        td[key] = torch.randn(*td.batch_size, rnn.num_layers, rnn.hidden_size)
    return td


@pytest.mark.parametrize("privileged,core,action_dist,detector", [
    ("traj", "lstm", "tanh_normal", "boxes"), ("none", "gru", "habitat", "box_image"),
    ("hgps_traj_latent", "lstm", "habitat", "boxes"), ("hgps", "gru", "tanh_normal", "boxes")])
def test_the_collection_policy_writes_what_the_agent_s_modules_write(privileged, core, action_dist, detector):
    """sda.models.collection runs the agent's layers on tensors: the same action (same
    seed), log-probability, loc, scale, value and next recurrent state as the actor and
    value head chained as TensorDict modules, with the state zeroed where is_init."""
    from tensordict.nn import TensorDictSequential
    from torchrl.envs.utils import ExplorationType, set_exploration_type

    from sda.models.collection import collection_policy
    agent = build_agent(ModelConfig(privileged=privileged, core=core, action_dist=action_dist, detector=detector,
                                    hidden_size=32, cnn_channels=4, perception_dim=16, latent_dim=8), OBS)
    chain, fused = TensorDictSequential(agent.actor, agent.value_head), collection_policy(agent)
    td = fake_batch((5,))
    td["prev_action"] = torch.rand(5, 2) * 2 - 1
    td = _carried_state(agent, td)
    state_keys = agent.core.in_keys[1:-1]
    for exploration in (ExplorationType.RANDOM, ExplorationType.DETERMINISTIC):
        with torch.no_grad(), set_exploration_type(exploration):
            torch.manual_seed(7)
            expected = chain(td.clone())
            torch.manual_seed(7)
            got = fused(td.clone())
        for key in ["action", "action_log_prob", "loc", "scale", "state_value", *(("next", k) for k in state_keys)]:
            torch.testing.assert_close(got[key], expected[key], rtol=0, atol=1e-6, msg=f"{key} ({exploration})")
    # a step that starts an episode ignores the state it was given
    restarted = td.clone()
    for key in state_keys:
        restarted[key][:2] = 123.0
    with torch.no_grad(), set_exploration_type(ExplorationType.DETERMINISTIC):
        torch.testing.assert_close(fused(restarted)["loc"], fused(td.clone())["loc"])



@pytest.mark.parametrize("precision", ["auto", "bfloat16", "float32"])
@pytest.mark.parametrize("detector", ["boxes", "box_image"])
def test_torch_compile_traces_the_perception_encoder_as_one_graph(precision, detector):
    """``compute_dtype`` is a constant to torch.compile: the encoder's forward, autocast
    block included, traces without a graph break (dynamo only; nothing is compiled)."""
    from sda.models.encoders import PerceptionEncoder
    encoder = PerceptionEncoder(1, 12, 16, 4, 8, 5, precision=precision, detector=detector)
    depth, bbox = torch.rand(3, 1, 12, 16), torch.rand(3, 1, 5)  # 3 frames of one camera
    explained = torch._dynamo.explain(encoder)(depth, bbox)
    torch._dynamo.reset()
    assert explained.graph_break_count == 0, [b.reason for b in explained.break_reasons]
    assert explained.graph_count == 1
