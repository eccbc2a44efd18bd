"""TD3 networks for goal-conditioned and plain observation envs (stable-baselines3's TD3 sizes)."""
from __future__ import annotations

from typing import Sequence

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.modules import MLP, AdditiveGaussianModule

#: stable-baselines3's TD3 ``net_arch``.
SB3_TD3_HIDDEN = (400, 300)


class _CatMLP(nn.Module):
    """Concatenates its inputs along the last dim, then an MLP, optionally squashed by tanh."""

    def __init__(self, out_features: int, hidden: Sequence[int], squash: bool):
        super().__init__()
        self.mlp = MLP(out_features=out_features, num_cells=list(hidden), activation_class=nn.ReLU)
        self.squash = squash

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        out = self.mlp(torch.cat(inputs, -1))
        return torch.tanh(out) if self.squash else out


def observation_keys(env) -> list[str]:
    """``["observation", "desired_goal"]`` for goal envs, else ``["observation"]``.

    The goal is concatenated inside the networks, never by an env transform, so that
    hindsight relabelling of ``desired_goal`` reaches them.
    """
    keys = ["observation"]
    if "desired_goal" in env.observation_spec.keys():
        keys.append("desired_goal")
    return keys


def make_td3_actor_critic(env, hidden: Sequence[int] = SB3_TD3_HIDDEN) -> tuple[TensorDictModule, TensorDictModule]:
    """Deterministic actor ``obs → action ∈ [-1, 1]^A`` and critic ``(obs, action) → state_action_value [1]``."""
    keys = observation_keys(env)
    action_dim = env.action_spec.shape[-1]
    actor = TensorDictModule(_CatMLP(action_dim, hidden, squash=True), in_keys=keys, out_keys=["action"])
    critic = TensorDictModule(_CatMLP(1, hidden, squash=False), in_keys=[*keys, "action"],
                              out_keys=["state_action_value"])
    with torch.no_grad():
        td = env.fake_tensordict()
        actor(td)
        critic(td)
    return actor, critic


def make_exploration_policy(actor: TensorDictModule, action_spec, sigma: float = 0.1) -> TensorDictSequential:
    """``actor`` followed by constant Gaussian noise of std ``sigma`` (clipped to the action bounds)."""
    noise = AdditiveGaussianModule(action_spec, sigma_init=1.0, sigma_end=1.0, mean=0.0, std=sigma)
    return TensorDictSequential(actor, noise)
