"""The stage-1 agent's collection policy as one module over plain tensors.

The agent (``sda.models.policy``) is a chain of TensorDict modules: the trajectory encoder,
the inputs, TorchRL's ``LSTMModule``/``GRUModule`` and the two heads, each reading and
writing a TensorDict. Called once per collected step on 64 sub-envs, that chain spends
more time in TensorDict bookkeeping (keys, reshapes, the recurrent module's padding logic)
than in its layers: about 5.4 ms a step against 2.3 ms for the same layers called on
tensors (AMD EPYC, AVX-512, 2 threads; docs/benchmarks.md). ``CollectionStep`` runs those
same layers, with the same weights, on the tensors the collector's TensorDict holds, and
one TorchRL ``ProbabilisticActor`` around it samples the action, so PPO reads the same
keys, values and log-probabilities as from the chain (tests/test_models.py compares them).

It only computes one step of the recurrent core (the collector's case); the PPO loss
still runs the chain in TorchRL's recurrent mode over whole sequences.
"""

from __future__ import annotations

import torch
from tensordict.nn import (
    ProbabilisticTensorDictSequential,
    TensorDictModule,
    TensorDictModuleBase,
    TensorDictSequential,
)
from torch import distributions as D
from torch import nn
from torchrl.modules import ProbabilisticActor

from sda.models.policy import Agent

IS_INIT = "is_init"  # TorchRL's InitTracker flag: the step starts an episode


class RecurrentStep(nn.Module):
    """One step of the agent's recurrent core on tensors: (features, recurrent state,
    is_init) -> (embed, next recurrent state), as TorchRL's ``LSTMModule``/``GRUModule``
    compute it outside recurrent mode: the incoming state is zeroed where ``is_init`` (a
    new episode), the core runs one time step, and each state is stored (..., layers,
    hidden). The same ``nn.LSTM``/``nn.GRU``, so the same weights."""

    def __init__(self, core: nn.Module):
        super().__init__()
        self.lstm = isinstance(getattr(core, "lstm", None), nn.LSTM)
        self.rnn = core.lstm if self.lstm else core.gru
        if core.in_keys[-1] != IS_INIT:
            raise ValueError(f"the recurrent core reads {core.in_keys}: expected its last in_key to be {IS_INIT!r}")
        self.in_keys = list(core.in_keys)  # features, the state ("recurrent_state_h", "_c" or one), is_init
        self.out_keys = list(core.out_keys)  # embed, the state under "next"

    def forward(self, features: torch.Tensor, *states_and_is_init: torch.Tensor):
        *states, is_init = states_and_is_init
        lead = features.shape[:-1]
        x = features.reshape(-1, 1, features.shape[-1])  # (batch, one time step, features)
        reset = is_init.reshape(-1, 1, 1)
        hidden = [torch.where(reset, 0.0, s.reshape(-1, *s.shape[-2:])).transpose(0, 1).contiguous()
                  for s in states]  # (layers, batch, hidden), as torch's RNNs take it
        y, out = self.rnn(x, tuple(hidden) if self.lstm else hidden[0])
        batch_first = [h.transpose(0, 1) for h in (out if self.lstm else (out,))]  # (batch, layers, hidden)
        return y[:, 0].reshape(*lead, -1), *(h.reshape(*lead, *h.shape[1:]) for h in batch_first)


def recurrent_step(core: nn.Module) -> TensorDictModule:
    """The core's one-step ``RecurrentStep`` as a TensorDict module with the core's keys: a
    drop-in for the core wherever a policy acts step by step (collection, evaluation)."""
    step = RecurrentStep(core)
    return TensorDictModule(step, in_keys=step.in_keys, out_keys=step.out_keys)


class CollectionStep(nn.Module):
    """One step of the trunk and both heads: (latent inputs, sensors, privileged inputs,
    recurrent state, is_init) -> (loc, scale, state value, next recurrent state)."""

    def __init__(self, agent: Agent):
        super().__init__()
        self.latent = agent.latent.module if agent.latent is not None else None
        self.latent_keys = tuple(agent.latent.in_keys) if agent.latent is not None else ()
        self.inputs = agent.inputs.module
        self.input_keys = tuple(agent.inputs.in_keys)  # sensors and privileged inputs, "z" among them
        self.core = RecurrentStep(agent.core)
        self.state_keys = tuple(self.core.in_keys[1:])  # the recurrent state and is_init
        self.next_state_keys = tuple(self.core.out_keys[1:])  # the state under "next"
        self.actor_head = agent.policy_head.module[0].module
        self.critic_head = agent.value_head.module
        read = [*self.latent_keys, *(k for k in self.input_keys if k != "z"), *self.state_keys]
        self.in_keys = list(dict.fromkeys(read))  # each once, in first-read order

    def forward(self, *values: torch.Tensor):
        named = dict(zip(self.in_keys, values, strict=True))
        if self.latent is not None:
            named["z"] = self.latent(*(named[k] for k in self.latent_keys))
        features, _ = self.inputs(*(named[k] for k in self.input_keys))
        embed, *states = self.core(features, *(named[k] for k in self.state_keys))
        loc, scale = self.actor_head(embed)
        return loc, scale, self.critic_head(embed), *states


def collection_policy(agent: Agent) -> ProbabilisticActor:
    """The collector's policy: ``CollectionStep`` writing "loc", "scale", "state_value" and
    the next recurrent state, and the agent's action distribution sampled from "loc" and
    "scale" with its log-probability, as the agent's own actor samples it."""
    step = CollectionStep(agent)
    sampler = agent.policy_head.module[-1]
    module = TensorDictModule(step, in_keys=step.in_keys,
                              out_keys=["loc", "scale", "state_value", *step.next_state_keys])
    return ProbabilisticActor(module, in_keys=list(sampler.in_keys), distribution_class=sampler.distribution_class,
                              distribution_kwargs=sampler.distribution_kwargs, return_log_prob=True)


class GeneratorSampler(TensorDictModuleBase):
    """Draws the action from the agent's distribution at ("loc", "scale") with noise from
    its own ``torch.Generator``, and scores it as ``ProbabilisticActor`` does
    (``dist.log_prob(action)``): x = mean + stddev * N(0, 1) of the base distribution, then
    the distribution's transforms (the TanhNormal's tanh). Always a random draw: it is for
    collection only.

    Why its own generator: a collector running in a thread beside the learner
    (``algo.collector=pipelined``) would otherwise share torch's global generator with the
    learner's minibatch order and entropy estimate, and which numbers each side got would
    depend on timing; with its own, they do not."""

    def __init__(self, sampler, generator: torch.Generator):
        super().__init__()
        self.distribution_class, self.distribution_kwargs = sampler.distribution_class, sampler.distribution_kwargs
        self.generator = generator
        self.in_keys = list(sampler.in_keys)
        self.out_keys = list(sampler.out_keys)  # the action and its log-probability
        if len(self.out_keys) != 2:
            raise ValueError(f"expected a sampler writing an action and its log-probability, not {self.out_keys}")

    def forward(self, tensordict):
        dist = self.distribution_class(*(tensordict.get(k) for k in self.in_keys), **self.distribution_kwargs)
        transformed = isinstance(dist, D.TransformedDistribution)
        base = dist.base_dist if transformed else dist
        mean = base.mean
        noise = torch.randn(mean.shape, generator=self.generator, dtype=mean.dtype, device=mean.device)
        action = mean + base.stddev * noise
        for transform in dist.transforms if transformed else ():
            action = transform(action)
        tensordict.set(self.out_keys[0], action)
        tensordict.set(self.out_keys[1], dist.log_prob(action))
        return tensordict


def drawing_from(policy, generator: torch.Generator) -> TensorDictSequential:
    """A collection policy (stage 1's ``collection_policy``, stage 2's chain: a probabilistic
    sequence whose last step, possibly nested, samples the action) with the same modules
    and weights, its action drawn by a ``GeneratorSampler`` from ``generator``: the same
    keys out."""
    modules = []
    while isinstance(policy, ProbabilisticTensorDictSequential):
        modules += list(policy.module[:-1])
        policy = policy.module[-1]
    return TensorDictSequential(*modules, GeneratorSampler(policy, generator))
