"""The imitation term of RLingua's actor loss, usable with any actor-critic loss module."""
from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule


def imitation_mse(actor: TensorDictModule, params: TensorDictBase, batch: TensorDictBase,
                  action_key: NestedKey = "action", weight: torch.Tensor | None = None) -> torch.Tensor:
    """``mean ‖π(s) − a_ctrl‖²`` over a ``[N]`` controller batch (summed over action dims).

    ``actor`` runs with ``params`` (a loss module's functional copy of its weights), so the
    gradient reaches the actor's parameters only. Call under deterministic exploration, so that
    π(s) is the mean action (loss methods ending in ``loss`` are wrapped that way by TorchRL).
    ``weight`` (``[N]``, optional) scales each sample's error before the mean.
    """
    with params.to_module(actor, preserve_module_state=False):
        pred = actor(batch.select(*actor.in_keys, strict=False)).get(action_key)
    return action_mse(pred, batch.get(action_key), weight)


def action_mse(pred: torch.Tensor, target: torch.Tensor, weight: torch.Tensor | None = None) -> torch.Tensor:
    """``mean ‖pred − target‖²`` over ``[N, A]`` actions (summed over A), each row scaled by ``weight [N]``."""
    error = (pred - target).pow(2).sum(-1)
    return (error if weight is None else error * weight).mean()


class ImitationLoss(LossModule):
    """λ_IM · MSE between the actor's action and the controller's, on ``td["controller"]``.

    Compose it with another loss module built on the same actor (``SACLoss``, ``DDPGLoss``, ...):
    it shares that actor's parameters, so summing both losses trains the actor on both terms.

    Args:
        actor_network: the actor (its deterministic output is compared with the controller's action).
        lambda_im: weight of the term.

    Input: ``td`` with the controller batch nested under ``tensor_keys.controller`` (``[N]``,
    holding the actor's in_keys and ``tensor_keys.controller_action``). Output:
    ``loss_imitation`` (0 with no gradient when the nested batch is absent or empty).
    """

    @dataclass
    class _AcceptedKeys:
        controller: NestedKey = "controller"
        controller_action: NestedKey = "action"

    default_keys = _AcceptedKeys
    tensor_keys: _AcceptedKeys
    out_keys = ["loss_imitation"]

    def __init__(self, actor_network: TensorDictModule, *, lambda_im: float = 1.0):
        super().__init__()
        self.convert_to_functional(actor_network, "actor_network", create_target_params=False)
        self.lambda_im = float(lambda_im)

    def _forward_value_estimator_keys(self, **kwargs) -> None:
        pass

    @property
    def in_keys(self):
        return [self.tensor_keys.controller]

    def imitation_loss(self, tensordict: TensorDictBase) -> torch.Tensor:
        batch = tensordict.get(self.tensor_keys.controller, None)
        if batch is None or batch.numel() == 0 or batch.shape[0] == 0:
            return torch.zeros(())
        mse = imitation_mse(self.actor_network, self.actor_network_params, batch, self.tensor_keys.controller_action)
        return self.lambda_im * mse

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return TensorDict(loss_imitation=self.imitation_loss(tensordict))
