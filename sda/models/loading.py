"""The one way to build an agent from a checkpoint, for training (stage 2 on a stage-1
run) and evaluation alike.

A checkpoint stores the ``TrainConfig`` it was trained with (builtin types); the agent is
rebuilt from those sections, sized from the specs of the env they describe, and given
its weights. Kinds (``AGENT_KINDS``, name -> builder):

* ``stage1``: the stage-1 policy with its privileged input (z = mu(trajectory), or hGPS);
* ``stage1_zero_z``: the same network with z = 0 and mu not run: the "no adaptation" control;
* ``stage2``: the stage-1 policy driven by the adapter's z_hat: no privileged input.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

from tensordict.nn import ProbabilisticTensorDictSequential, TensorDictModule, TensorDictSequential
from torchrl.envs import TransformedEnv

from sda import __version__ as SDA_VERSION
from sda.checkpoint import STRUCTURAL, check_compatible, config_differences, load_checkpoint, resolve_checkpoint
from sda.models.config import ModelConfig, ObsShape, Stage2Config
from sda.models.policy import Agent, build_agent
from sda.models.stage2 import Adapter, build_adapter, build_stage2_agent
from sda.sim.config import SimConfig, make_config
from sda.sim.detector import BOX_SIZE
from sda.transforms.stack import TransformsConfig, make_env

SENSOR_SETTINGS = {"env": STRUCTURAL["env"]}  # what an evaluation env must share with the checkpoint


def env_shapes(sim: SimConfig, transforms: TransformsConfig) -> ObsShape:
    """The observation and action shapes of the env these configs build, computed from the
    configs alone: loading an agent builds no simulator (tests/test_models.py checks them
    against the specs of a built env for every experiment row)."""
    return ObsShape(cameras=len(sim.cameras), height=sim.depth_height, width=sim.depth_width,
                    traj_length=transforms.traj_length, boxes=BOX_SIZE)


@dataclass
class LoadedAgent:
    kind: str
    policy: ProbabilisticTensorDictSequential  # what acts: observations -> "action"
    primers: list  # its recurrent-state primers, appended to the env it runs in
    transforms: TransformsConfig  # the transform stack it was trained with
    checkpoint: Path
    config: dict  # the checkpoint's TrainConfig, as builtin types
    stage1: Agent  # the stage-1 network under the policy
    adapter: Adapter | None  # stage 2 only

    def make_env(self, sim: SimConfig, num_envs: int, seed: int = 0, device: str = "cpu") -> TransformedEnv:
        """A batched env on ``sim``'s scenes with the transforms and primers this agent needs."""
        return make_env(num_envs, sim, self.transforms, seed, device, primers=self.primers)


def _stage1(agent: Agent, model: ModelConfig, stage2, state: dict, hold_every, file):
    return agent.actor, [agent.make_primer()], None


def _stage1_zero_z(agent: Agent, model: ModelConfig, stage2, state: dict, hold_every, file):
    if agent.latent is None:
        raise ValueError(f"agent=stage1_zero_z needs a model with a trajectory latent; this one has "
                         f"model.privileged={model.privileged!r}")
    zeros = TensorDictModule(lambda prev: prev.new_zeros(prev.shape[:-1] + (model.latent_dim,)),
                             in_keys=["prev_action"], out_keys=["z"])
    policy = ProbabilisticTensorDictSequential(TensorDictSequential(zeros, agent.inputs, agent.core),
                                               agent.policy_head)
    return policy, [agent.make_primer()], None


def _stage2(agent: Agent, model: ModelConfig, stage2: Stage2Config, state: dict, hold_every, file):
    adapter = build_adapter(model, stage2, agent.obs)
    load_weights(adapter, state.get("adapter"), file, "adapter")
    wired = build_stage2_agent(agent, adapter, "z_hat", hold_every or stage2.hold_every)
    return wired.policy, wired.primers, adapter


def saved_section(build, saved: dict, section: str, file):
    """``build(**settings)`` of one config section of a checkpoint (a config dataclass, or
    ``make_config`` for the env), with an error that says what is wrong with the file: a
    section that is missing (not written by train.py; ``load_checkpoint`` refused one that
    is not a mapping), settings this version does not know (written by a newer version of
    SDA), or a setting its config class refuses."""
    values = saved.get(section)
    if values is None:
        raise ValueError(f"checkpoint {file} has a malformed config: its {section!r} section is missing "
                         "(was it written by train.py?)")
    known = {f.name for f in dataclasses.fields(SimConfig if build is make_config else build)}
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f"checkpoint {file} has setting(s) this version of SDA ({SDA_VERSION}) does not know: "
                         f"{', '.join(f'{section}.{k}' for k in unknown)}; it was probably written by a newer "
                         "version: upgrade sda to load it")
    try:
        return build(**values)
    except (TypeError, ValueError) as err:  # the config's own check, which names the setting
        raise ValueError(f"checkpoint {file} holds an invalid config setting: {err}") from None


def load_weights(module, weights, file, entry: str = "model") -> None:
    """Load a checkpoint's state dict (its ``entry``: the policy's "model", stage 2's
    "adapter") into ``module``, naming the file when it holds no weights or weights of
    another network (torch's own message lists every key)."""
    if not isinstance(weights, dict) or not weights:
        raise ValueError(f"checkpoint {file} holds no {entry} weights (its {entry!r} entry is "
                         f"{'empty' if isinstance(weights, dict) else type(weights).__name__})")
    expected = module.state_dict()
    missing, unexpected = sorted(set(expected) - set(weights)), sorted(set(weights) - set(expected))
    wrong = sorted(k for k in set(expected) & set(weights)
                   if getattr(weights[k], "shape", None) != expected[k].shape)
    if missing or unexpected or wrong:
        raise ValueError(f"checkpoint {file} holds {entry} weights of another network than its config describes: "
                         f"{len(missing)} missing (e.g. {missing[:2]}), {len(unexpected)} unexpected "
                         f"(e.g. {unexpected[:2]}), {len(wrong)} of another shape (e.g. {wrong[:2]})")
    module.load_state_dict(weights)


AGENT_KINDS = {"stage1": _stage1, "stage1_zero_z": _stage1_zero_z, "stage2": _stage2}
STAGE_OF_KIND = {"stage1": 1, "stage1_zero_z": 1, "stage2": 2}


def load_agent(checkpoint, kind: str, sim: SimConfig | None = None, hold_every: int | None = None,
               option: str = "checkpoints", transform_overrides: dict | None = None,
               fits: tuple[dict, dict] | None = None) -> LoadedAgent:
    """The agent of ``kind`` from a checkpoint file or run directory.

    ``sim``, when given, is the config it will run on: its sensors must be those it was
    trained with. ``fits``, for training on from it, is (the run's config as builtin types,
    the structural keys it must share: ``sda.checkpoint.STRUCTURAL``), checked here before
    any network is built. ``hold_every`` overrides a stage-2 agent's latent update period;
    ``transform_overrides`` (noise settings) its env's transforms. ``option`` names the
    config key that gave the path, in error messages.
    """
    if kind not in AGENT_KINDS:
        raise ValueError(f"agent={kind!r} is not a trained agent; expected one of {sorted(AGENT_KINDS)}")
    file = resolve_checkpoint(checkpoint, option)
    state = load_checkpoint(file)
    saved = state["config"]
    stage = 2 if "adapter" in state else 1
    if stage != STAGE_OF_KIND[kind]:
        hint = "agent=stage2" if stage == 2 else "agent=stage1 or stage1_zero_z"
        raise ValueError(f"{option}={checkpoint}: agent={kind} needs a stage-{STAGE_OF_KIND[kind]} checkpoint; "
                         f"{file} is a stage-{stage} one (use {hint})")
    if fits is not None:
        run_config, structural = fits
        check_compatible(saved, run_config, file, structural)
    model = saved_section(ModelConfig, saved, "model", file)
    transforms = saved_section(TransformsConfig, saved, "transforms", file)
    trained_sim = saved_section(make_config, saved, "env", file)
    if sim is not None:
        diffs = config_differences(saved, {"env": dataclasses.asdict(sim)}, SENSOR_SETTINGS)
        if diffs:
            raise ValueError(f"checkpoint {file} was trained with other sensors: " + "; ".join(diffs))
    stage2 = saved_section(Stage2Config, saved, "stage2", file) if stage == 2 else None
    if stage2 is not None:
        transforms = stage2.env_transforms(transforms)
    agent = build_agent(model, env_shapes(trained_sim, transforms))
    load_weights(agent.modules, state["model"], file)
    policy, primers, adapter = AGENT_KINDS[kind](agent, model, stage2, state, hold_every, file)
    transforms = dataclasses.replace(transforms, **(transform_overrides or {}))
    return LoadedAgent(kind, policy, primers, transforms, file, saved, agent, adapter)


def trained_sensors(path) -> list[str]:
    """Overrides giving an env the sensors the checkpoint was trained with (a policy can
    only be evaluated with its own sensors: the hGPS Baseline has three cameras)."""
    env = load_checkpoint(resolve_checkpoint(path))["config"]["env"]

    def value(v):
        return f"[{','.join(map(str, v))}]" if isinstance(v, list) else str(v)
    return [f"env.{key}={value(env[key])}" for key in SENSOR_SETTINGS["env"]]
