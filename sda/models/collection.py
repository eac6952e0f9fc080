"""The stage-1 agent's collection policy as one module over plain tensors.

The agent (``sda.models.policy``) is a chain of TensorDict modules: the trajectory encoder,
the inputs, TorchRL's ``LSTMModule``/``GRUModule`` and the two heads, each reading and
writing a TensorDict. Called once per collected step on 64 sub-envs, that chain spends
more time in TensorDict bookkeeping (keys, reshapes, the recurrent module's padding logic)
than in its layers: about 5.4 ms a step against 2.3 ms for the same layers called on
tensors (AMD EPYC, AVX-512, 2 threads; docs/benchmarks.md). ``CollectionStep`` runs those
same layers, with the same weights, on the tensors the collector's TensorDict holds, and
one TorchRL ``ProbabilisticActor`` around it samples the action, so PPO reads the same
keys, values and log-probabilities as from the chain (tests/test_train.py compares them).

It only computes one step of the recurrent core (the collector's case); the PPO loss
still runs the chain in TorchRL's recurrent mode over whole sequences.
"""

from __future__ import annotations

import torch
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.modules import ProbabilisticActor

from sda.models.policy import Agent

IS_INIT = "is_init"  # TorchRL's InitTracker flag: the step starts an episode


class CollectionStep(nn.Module):
    """One step of the trunk and both heads: (latent inputs, sensors, privileged inputs,
    recurrent state, is_init) -> (loc, scale, state value, next recurrent state).

    The recurrent step follows TorchRL's ``LSTMModule``/``GRUModule`` outside recurrent
    mode: the incoming state is zeroed where ``is_init`` (a new episode), the core runs one
    time step, and the state it returns is the next step's, stored (batch, layers, hidden)."""

    def __init__(self, agent: Agent):
        super().__init__()
        self.latent = agent.latent.module if agent.latent is not None else None
        self.latent_keys = tuple(agent.latent.in_keys) if agent.latent is not None else ()
        self.inputs = agent.inputs.module
        self.input_keys = tuple(agent.inputs.in_keys)  # sensors and privileged inputs, "z" among them
        core = agent.core
        self.lstm = isinstance(getattr(core, "lstm", None), nn.LSTM)
        self.rnn = core.lstm if self.lstm else core.gru
        self.state_keys = tuple(core.in_keys[1:-1])  # ("recurrent_state_h", "recurrent_state_c") or one
        self.next_state_keys = tuple(core.out_keys[1:])  # the same under "next"
        if core.in_keys[-1] != IS_INIT:
            raise ValueError(f"the recurrent core reads {core.in_keys}: expected its last in_key to be {IS_INIT!r}")
        self.actor_head = agent.policy_head.module[0].module
        self.critic_head = agent.value_head.module
        read = [*self.latent_keys, *(k for k in self.input_keys if k != "z"), *self.state_keys, IS_INIT]
        self.in_keys = list(dict.fromkeys(read))  # each once, in first-read order

    def forward(self, *values: torch.Tensor):
        named = dict(zip(self.in_keys, values, strict=True))
        if self.latent is not None:
            named["z"] = self.latent(*(named[k] for k in self.latent_keys))
        features, _ = self.inputs(*(named[k] for k in self.input_keys))
        embed, states = self.core_step(features, [named[k] for k in self.state_keys], named[IS_INIT])
        loc, scale = self.actor_head(embed)
        return loc, scale, self.critic_head(embed), *states

    def core_step(self, features: torch.Tensor, states: list[torch.Tensor], is_init: torch.Tensor):
        lead = features.shape[:-1]
        x = features.reshape(-1, 1, features.shape[-1])  # (batch, one time step, features)
        reset = is_init.reshape(-1, 1, 1)
        hidden = [torch.where(reset, 0.0, s.reshape(-1, *s.shape[-2:])).transpose(0, 1).contiguous()
                  for s in states]  # (layers, batch, hidden), as torch's RNNs take it
        y, out = self.rnn(x, tuple(hidden) if self.lstm else hidden[0])
        batch_first = [h.transpose(0, 1) for h in (out if self.lstm else (out,))]  # (batch, layers, hidden)
        return y[:, 0].reshape(*lead, -1), [h.reshape(*lead, *h.shape[1:]) for h in batch_first]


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
