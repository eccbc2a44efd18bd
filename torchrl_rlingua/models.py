"""TD3 networks for goal-conditioned and plain observation envs (stable-baselines3's TD3 sizes)."""
from __future__ import annotations

import warnings
from pathlib import Path
from typing import Sequence

import torch
from tensordict.nn import TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.modules import MLP, AdditiveGaussianModule

#: stable-baselines3's TD3 ``net_arch``.
SB3_TD3_HIDDEN = (400, 300)


class InputNormalizer(nn.Module):
    """Running z-score of a network's observation inputs: ``clamp((x − mean) / max(std, eps), ±clip)``.

    The observation normaliser of HER (Andrychowicz et al. 2017; not in the RLingua paper): the
    statistics cover every observation passed to :meth:`update` so far, never gradients. Until the
    first update it is the identity. One instance is shared by the actor and the critic.

    The statistics are module *extra state*, not buffers: TorchRL losses copy parameters and
    buffers into functional copies (the target networks, each critic of the ensemble), where a
    buffer updated on the live module would go stale, while extra state is seen by every copy and
    still travels in ``state_dict()``.

    Args:
        in_keys: the observation entries, in the order the networks concatenate them.
        eps: floor of the std (in the entries' units; 0.01 as in HER).
        clip: bound of the normalised values.

    Shapes: :meth:`forward` maps ``[*B, D]`` to ``[*B, D]``, ``D`` the summed size of ``in_keys``.
    """

    def __init__(self, in_keys: Sequence, eps: float = 1e-2, clip: float = 5.0):
        super().__init__()
        if eps <= 0 or clip <= 0:
            raise ValueError(f"eps and clip must be > 0, got {eps} and {clip}")
        self.in_keys = list(in_keys)
        self.eps, self.clip = float(eps), float(clip)
        self._stats = None  # float64 [3, D]: count, sum, sum of squares
        self._loc = self._scale = None

    @torch.no_grad()
    def update(self, tensordict) -> None:
        """Add the ``in_keys`` entries of ``tensordict`` (any batch shape) to the statistics."""
        x = torch.cat([tensordict.get(k) for k in self.in_keys], -1)
        x = x.reshape(-1, x.shape[-1]).double()
        stats = torch.stack([torch.full_like(x[0], len(x)), x.sum(0), x.square().sum(0)])
        if self._stats is not None and self._stats.shape != stats.shape:
            raise ValueError(f"InputNormalizer was fitted on {self._stats.shape[-1]} features, got {stats.shape[-1]}")
        self._set_stats(stats if self._stats is None else self._stats + stats)

    def _set_stats(self, stats: torch.Tensor) -> None:
        count, total, squares = stats
        mean = total / count
        var = (squares / count - mean.square()).clamp_min(0)
        self._stats = stats
        self._loc = mean.float()
        self._scale = var.sqrt().clamp_min(self.eps).float()

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self._loc is None:
            return x
        return ((x - self._loc.to(x.device)) / self._scale.to(x.device)).clamp(-self.clip, self.clip)

    def get_extra_state(self):
        return {"stats": self._stats}

    def set_extra_state(self, state) -> None:
        if state["stats"] is not None:
            self._set_stats(state["stats"].double().clone())  # not a view of a checkpoint file

    def extra_repr(self) -> str:
        seen = 0 if self._stats is None else int(self._stats[0, 0])
        return f"in_keys={self.in_keys}, eps={self.eps}, clip={self.clip}, observations={seen}"


class _CatMLP(nn.Module):
    """Concatenates its inputs along the last dim, then an MLP, optionally squashed by tanh.

    With a ``normalizer``, the first ``n_normalized`` inputs (the observations, not the critic's
    action) go through it before the concatenation with the rest.

    ``bf16=True`` runs the hidden layers under CPU/GPU bfloat16 autocast (parameters, gradients
    and optimiser state stay float32) and the output layer in float32: Q-values of ~-40 would
    otherwise be rounded to bf16's 8-bit mantissa (steps of 0.25) before the TD error.
    """

    def __init__(self, out_features: int, hidden: Sequence[int], squash: bool, bf16: bool = False,
                 normalizer: InputNormalizer | None = None, n_normalized: int = 0):
        super().__init__()
        self.mlp = MLP(out_features=out_features, num_cells=list(hidden), activation_class=nn.ReLU)
        self.squash = squash
        self.bf16 = bf16
        self.normalizer = normalizer
        self.n_normalized = n_normalized

    def forward(self, *inputs: torch.Tensor) -> torch.Tensor:
        if self.normalizer is not None:
            inputs = (self.normalizer(torch.cat(inputs[:self.n_normalized], -1)), *inputs[self.n_normalized:])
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
    """``["observation", "desired_goal"]`` for goal envs, else ``["observation"]``; plus
    ``"base_action"`` on residual envs (:class:`~torchrl_rlingua.controllers.residual.ControllerResidual`).

    The goal is concatenated inside the networks, never by an env transform, so that
    hindsight relabelling of ``desired_goal`` reaches them.
    """
    present = env.observation_spec.keys()
    return ["observation", *(key for key in ("desired_goal", "base_action") if key in present)]


def cpu_has_native_bf16(cpuinfo: str | Path = "/proc/cpuinfo") -> bool | None:
    """Whether this CPU multiplies bfloat16 natively (AMX-BF16 or AVX512-BF16); ``None`` if unknown."""
    try:
        flags = Path(cpuinfo).read_text().split()
    except OSError:
        return None
    return "amx_bf16" in flags or "avx512_bf16" in flags


def make_td3_actor_critic(env, hidden: Sequence[int] = SB3_TD3_HIDDEN, *, precision: str = "fp32",
                          normalizer: InputNormalizer | None = None,
                          actor_hidden: Sequence[int] | None = None) -> tuple[TensorDictModule, TensorDictModule]:
    """Deterministic actor ``obs → action ∈ [-1, 1]^A`` and critic ``(obs, action) → state_action_value [1]``.

    ``hidden``: hidden layer sizes of the critic, and of the actor unless ``actor_hidden`` is given.

    ``precision="bf16"``: hidden layers under bfloat16 autocast (see ``_CatMLP``); ~40% less
    time per TD3 update on CPUs with AMX/AVX512-BF16 (benchmarks/speed.py), several times slower on
    CPUs without (a warning says so, from :func:`cpu_has_native_bf16`).
    ``normalizer``: an :class:`InputNormalizer` over :func:`observation_keys` shared by both
    networks (the caller feeds it with :meth:`InputNormalizer.update`).
    """
    if precision not in ("fp32", "bf16"):
        raise ValueError(f"precision must be 'fp32' or 'bf16', got {precision!r}")
    bf16 = precision == "bf16"
    if bf16 and cpu_has_native_bf16() is False:
        # Measured on an AVX2-only EPYC (speed.py --floor): 184 ms per bare bf16 update, 14 ms in fp32.
        warnings.warn("precision='bf16' on a CPU without AMX-BF16 or AVX512-BF16: bfloat16 matmuls are "
                      "emulated there and the update runs several times slower than fp32", stacklevel=2)
    keys = observation_keys(env)
    if normalizer is not None and normalizer.in_keys != keys:
        raise ValueError(f"the normalizer's in_keys {normalizer.in_keys} must be the networks' observations {keys}")
    action_dim = env.action_spec.shape[-1]
    norm = {"normalizer": normalizer, "n_normalized": len(keys)}
    actor_hidden = hidden if actor_hidden is None else actor_hidden
    actor = TensorDictModule(_CatMLP(action_dim, actor_hidden, squash=True, bf16=bf16, **norm), in_keys=keys,
                             out_keys=["action"])
    critic = TensorDictModule(_CatMLP(1, hidden, squash=False, bf16=bf16, **norm), in_keys=[*keys, "action"],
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
