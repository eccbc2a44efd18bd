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
    """Concatenates its inputs along the last dim, then an MLP, optionally squashed by tanh.

    ``bf16=True`` runs the hidden layers under CPU/GPU bfloat16 autocast (parameters, gradients
    and optimiser state stay float32) and the output layer in float32: Q-values of ~-40 would
    otherwise be rounded to bf16's 8-bit mantissa (steps of 0.25) before the TD error.
    """

    def __init__(self, out_features: int, hidden: Sequence[int], squash: bool, bf16: bool = False):
        super().__init__()
        self.mlp = MLP(out_features=out_features, num_cells=list(hidden), activation_class=nn.ReLU)
        self.squash = squash
        self.bf16 = bf16

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        x = torch.cat(inputs, -1)
        if self.bf16:
            *body, head = self.mlp
            with torch.autocast(x.device.type, dtype=torch.bfloat16):
                for layer in body:
                    x = layer(x)
            out = head(x.float())
        else:
            out = self.mlp(x)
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


def make_td3_actor_critic(env, hidden: Sequence[int] = SB3_TD3_HIDDEN, *,
                          precision: str = "fp32") -> tuple[TensorDictModule, TensorDictModule]:
    """Deterministic actor ``obs → action ∈ [-1, 1]^A`` and critic ``(obs, action) → state_action_value [1]``.

    ``precision="bf16"``: hidden layers under bfloat16 autocast (see ``_CatMLP``); ~40% less
    time per TD3 update on CPUs with AMX/AVX512-BF16 (benchmarks/speed.py), slower on CPUs without.
    """
    if precision not in ("fp32", "bf16"):
        raise ValueError(f"precision must be 'fp32' or 'bf16', got {precision!r}")
    bf16 = precision == "bf16"
    keys = observation_keys(env)
    action_dim = env.action_spec.shape[-1]
    actor = TensorDictModule(_CatMLP(action_dim, hidden, squash=True, bf16=bf16), in_keys=keys, out_keys=["action"])
    critic = TensorDictModule(_CatMLP(1, hidden, squash=False, bf16=bf16), in_keys=[*keys, "action"],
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
