"""`ControllerResidual`: an env transform that makes the agent's action a correction of a controller's.

Residual policy learning (Silver et al. 2018, "Residual Policy Learning"; Johannink et al. 2019,
"Residual Reinforcement Learning for Robot Control"; not in the RLingua paper): the env executes

    a_env = clamp(a_controller(s) + scale · a, low, high)

where ``a`` is what the agent outputs. A policy that outputs 0 *is* the controller, so learning starts
from the controller's success instead of from an imitation of it, and ``scale`` bounds how far the
learnt correction may take the action from the controller's. This is for tasks where imitation is
too coarse to inherit the controller (FetchSlide, where one strike's speed decides the episode;
docs/fetch.md).

The controller acts on every new observation (after a reset and after each step), exactly once, so
a stateful controller sees its episode as it would alone. Its action is written as an observation
entry ``base_action`` (root after a reset, ``next`` after a step), so the networks can read it
and the replay buffers store it beside the state it was computed from.

Entries (``B`` = batch shape, ``A`` = action size)::

    in (inverse, before the step): action f32[*B, A] (the correction, in [-1, 1]), base_action f32[*B, A]
    out (after a reset / a step):   base_action f32[*B, A] (the controller's normalised action; 0 where
                                    it failed)

Hindsight relabelling does not fit a residual task: the controller's action depends on the goal, so
a transition stored under one goal is not a transition of the residual task under another.
"""
from __future__ import annotations

import torch
from tensordict import TensorDictBase
from torchrl.envs import Transform

BASE_ACTION_KEY = "base_action"


class ControllerResidual(Transform):
    """``a_env = clamp(a_controller(s) + scale · a)`` (see the module docstring).

    Args:
        controller: a :class:`~torchrl_rlingua.controllers.ControllerModule` on the env's layouts (one per
            env: a stateful controller keeps its episode's state).
        scale: the largest correction per action dimension, in the env's normalised action units (> 0).
        action_key: the env's action entry.
        base_key: where the controller's action is written (not ``controller_action``, the key of the
            controller labels that imitation reads with their ``controller_ok`` flags).
    """

    def __init__(self, controller, scale: float, *, action_key: str = "action",
                 base_key: str = BASE_ACTION_KEY):
        if not scale > 0:
            raise ValueError(f"scale must be > 0, got {scale}")
        super().__init__(in_keys=[], out_keys=[base_key], in_keys_inv=[action_key], out_keys_inv=[action_key])
        self.controller = controller
        self.scale = float(scale)
        self.action_key, self.base_key = action_key, base_key
        self._bounds: tuple[torch.Tensor, torch.Tensor] | None = None

    def _bounds_of_parent(self) -> tuple[torch.Tensor, torch.Tensor]:
        if self._bounds is None:
            space = self.parent.full_action_spec[self.action_key].space
            self._bounds = (torch.as_tensor(space.low), torch.as_tensor(space.high))
        return self._bounds

    def _write(self, tensordict: TensorDictBase) -> TensorDictBase:
        actions, _ = self.controller.actions(tensordict)
        tensordict.set(self.base_key, actions.to(torch.float32))
        return tensordict

    def _reset(self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase) -> TensorDictBase:
        return self._write(tensordict_reset)

    def _step(self, tensordict: TensorDictBase, next_tensordict: TensorDictBase) -> TensorDictBase:
        return self._write(next_tensordict)

    def _call(self, next_tensordict: TensorDictBase) -> TensorDictBase:
        return next_tensordict  # the controller runs in _step / _reset only: once per observation

    def _inv_call(self, tensordict: TensorDictBase) -> TensorDictBase:
        base = tensordict.get(self.base_key, None)
        if base is None:
            raise KeyError(f"ControllerResidual: no {self.base_key!r} in the step's input: "
                           f"step the env with the data of its last reset or step")
        correction = tensordict.get(self.action_key)
        low, high = self._bounds_of_parent()
        action = (base.to(correction.dtype) + self.scale * correction).clamp(low.to(correction), high.to(correction))
        tensordict.set(self.action_key, action)
        return tensordict

    def transform_observation_spec(self, observation_spec):
        observation_spec[self.base_key] = self.parent.full_action_spec[self.action_key].clone()
        return observation_spec

    def extra_repr(self) -> str:
        return f"scale={self.scale}, controller={getattr(self.controller, 'name', self.controller)!r}"
