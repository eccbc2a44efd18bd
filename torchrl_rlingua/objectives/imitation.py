"""The imitation term of RLingua's actor loss, usable with any actor-critic loss module."""
from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModule
from tensordict.utils import NestedKey
from torchrl.objectives import LossModule


RELABELLED = ("her", "relabelled")


def imitation_mse(actor: TensorDictModule, params: TensorDictBase, batch: TensorDictBase,
                  action_key: NestedKey = "action", weight: torch.Tensor | None = None,
                  relabelled_key: NestedKey = RELABELLED, dim_weights: torch.Tensor | None = None,
                  keep: torch.Tensor | None = None) -> torch.Tensor:
    """``mean ‖π(s) − a_ctrl‖²`` over a ``[N]`` controller batch (summed over action dims).

    ``actor`` runs with ``params`` (a loss module's functional copy of its weights), so the
    gradient reaches the actor's parameters only. Call under deterministic exploration, so that
    π(s) is the mean action (loss methods ending in ``loss`` are wrapped that way by TorchRL).
    ``weight`` (``[N]``, optional) scales each sample's error before the mean. Rows whose goal
    was relabelled by hindsight (``relabelled_key``, when present) are left out: the controller
    chose its action for the original goal, so it is no label for the relabelled observation.
    ``dim_weights`` (``[A]``, optional): see :func:`action_mse`. ``keep`` (``bool[N]``, optional):
    only these rows count (e.g. the steps of episodes that succeeded).
    """
    with params.to_module(actor, preserve_module_state=False):
        pred = actor(batch.select(*actor.in_keys, strict=False)).get(action_key)
    return action_mse(pred, batch.get(action_key), weight, both(original_goal_mask(batch, relabelled_key), keep),
                      dim_weights)


def _combine(a: torch.Tensor | None, b: torch.Tensor | None, op) -> torch.Tensor | None:
    """``op(a, b)``, or whichever of the two is not None (None when both are)."""
    if a is None or b is None:
        return b if a is None else a
    return op(a, b)


def both(a: torch.Tensor | None, b: torch.Tensor | None) -> torch.Tensor | None:
    """The conjunction of two optional ``bool[N]`` masks (None: no mask)."""
    return _combine(a, b, torch.logical_and)


def times(a: torch.Tensor | None, b: torch.Tensor | None) -> torch.Tensor | None:
    """The product of two optional ``[N]`` row weights (None: weight 1)."""
    return _combine(a, b, torch.mul)


def original_goal_mask(batch: TensorDictBase, relabelled_key: NestedKey = RELABELLED) -> torch.Tensor | None:
    """``bool[N]``: True for rows that kept the goal they were collected with (None: no HER entry)."""
    relabelled = batch.get(relabelled_key, None)
    return None if relabelled is None else ~relabelled.reshape(batch.shape[0]).bool()


def action_mse(pred: torch.Tensor, target: torch.Tensor, weight: torch.Tensor | None = None,
               mask: torch.Tensor | None = None, dim_weights: torch.Tensor | None = None) -> torch.Tensor:
    """``mean ‖pred − target‖²`` over ``[N, A]`` actions (summed over A), each row scaled by ``weight [N]``.

    With ``mask`` (``bool[N]``) the mean runs over the masked-in rows only (0 when there are none).
    ``dim_weights`` (``[A]``) scales each action dimension's squared error before the sum, for a
    dimension whose useful commands are much finer than the others' (PandaStack's finger squeeze).
    """
    error = (pred - target).pow(2)
    error = (error if dim_weights is None else error * dim_weights).sum(-1)
    if weight is not None:
        error = error * weight
    if mask is None:
        return error.mean()
    return torch.where(mask, error, torch.zeros_like(error)).sum() / mask.sum().clamp_min(1)


class ImitationLoss(LossModule):
    """λ_IM · MSE between the actor's action and the controller's, on ``td["controller"]``.

    Compose it with another loss module built on the same actor (``SACLoss``, ``DDPGLoss``, ...):
    it shares that actor's parameters, so summing both losses trains the actor on both terms.

    Args:
        actor_network: the actor (its deterministic output is compared with the controller's action).
        lambda_im: weight of the term.

    Input: ``td`` with the controller batch nested under ``tensor_keys.controller`` (``[N]``,
    holding the actor's in_keys and ``tensor_keys.controller_action``). Output:
    ``loss_imitation`` (0 with no gradient when the nested batch is absent or empty). Rows
    flagged ``tensor_keys.relabelled`` (hindsight-relabelled goals) do not count.
    """

    @dataclass
    class _AcceptedKeys:
        controller: NestedKey = "controller"
        controller_action: NestedKey = "action"
        relabelled: NestedKey = RELABELLED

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
        mse = imitation_mse(self.actor_network, self.actor_network_params, batch, self.tensor_keys.controller_action,
                            relabelled_key=self.tensor_keys.relabelled)
        return self.lambda_im * mse

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        return TensorDict(loss_imitation=self.imitation_loss(tensordict))
