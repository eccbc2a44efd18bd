"""An exponential moving average of a network's weights, for evaluation (not in the RLingua paper)."""
from __future__ import annotations

from contextlib import contextmanager

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictParams
from torch import nn


class WeightAverage(nn.Module):
    """``θ̄ ← (1 − tau)·θ̄ + tau·θ`` after each :meth:`update`: a slow copy of a network's weights.

    TD3's target actor is such an average (``tau`` = 0.005 per actor update) kept for the critic's
    targets; this one is kept for evaluation, usually slower. On PandaSlide the online actor's eval
    success swings between 0.48 and 0.88 from one eval to the next on its plateau while the
    controller labels it imitates stay fixed: the swings are the weights' optimisation noise, which
    an average smooths.

    Args:
        params: the live weights, e.g. a loss module's ``actor_network_params``; the average starts
            as a copy of them.
        tau: weight of the live weights in each update, in (0, 1].

    Use :meth:`applied_to` to run the network with the averaged weights; modules the parameters
    do not cover (an :class:`~torchrl_rlingua.models.InputNormalizer`'s statistics) stay live.
    A :class:`torchrl.checkpoint.Checkpoint` component (``state_dict`` holds the average).
    """

    def __init__(self, params: TensorDictBase, tau: float = 0.001):
        super().__init__()
        if not 0 < tau <= 1:
            raise ValueError(f"tau must be in (0, 1], got {tau}")
        self.tau = float(tau)
        self.average = TensorDictParams(params.data.clone(), no_convert=True)

    @torch.no_grad()
    def update(self, params: TensorDictBase) -> None:
        """Move the average towards ``params`` (the same structure as at construction)."""
        self.average.data.lerp_(params.data, self.tau)

    @contextmanager
    def applied_to(self, module: nn.Module):
        """Within the block, ``module`` computes with the averaged weights; its own come back after."""
        device = next(module.parameters()).device
        with self.average.data.to(device).to_module(module):
            yield module

    def extra_repr(self) -> str:
        return f"tau={self.tau}"
