"""panda-gym v3 tasks as TorchRL envs, ready for the mixed collector and hindsight relabelling.

Entries of every step (``B`` = env batch size, ``G`` = goal size: 3, or 6 for PandaStack)::

    observation    f32[*B, obs_dim]   robot state then object states (see ``PANDA_OBSERVATION_LAYOUTS``)
    achieved_goal  f32[*B, G]
    desired_goal   f32[*B, G]
    is_init        bool[*B, 1]        first step of an episode (resets stateful controllers)
    next/success   bool[*B, 1]        panda-gym's ``info["is_success"]`` after the step
    next/reward    f32[*B, 1]         -1 until the goal is reached, 0 on it (panda-gym's sparse reward)

Termination: panda-gym v3 ends an episode on success (``terminated = is_success``). That flag
is a function of ``(next achieved_goal, desired_goal)``, so a transition whose goal is relabelled
needs it recomputed, never copied: :class:`~torchrl_rlingua.data.GoalRelabel` does this with
:func:`panda_goal_reached`, the same test panda-gym applies.
"""
from __future__ import annotations

import functools
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from tensordict import TensorDictBase
from torchrl.data import Composite, Unbounded
from torchrl.envs import Compose, GymWrapper, InitTracker, RewardSum, StepCounter, TransformedEnv
from torchrl.envs.gym_like import BaseInfoDictReader

from .panda_layouts import PANDA_ACTION_LAYOUTS, PANDA_OBSERVATION_LAYOUTS, canonical_task

#: panda-gym's ``distance_threshold`` of each v3 task (Stack's spans both objects' 6-D goal).
PANDA_DISTANCE_THRESHOLDS = {"PandaReach": 0.05, "PandaPush": 0.05, "PandaPickAndPlace": 0.05,
                             "PandaSlide": 0.05, "PandaStack": 0.1}


def panda_goal_reached(achieved_goal: torch.Tensor, desired_goal: torch.Tensor, threshold: float = 0.05) -> torch.Tensor:
    """panda-gym's success test: ``‖achieved − desired‖ < threshold`` over the whole goal.

    Args:
        achieved_goal, desired_goal: ``[..., G]``.
    Returns:
        bool ``[..., 1]``.
    """
    return (achieved_goal - desired_goal).norm(dim=-1, keepdim=True) < threshold


def panda_sparse_reward(achieved_goal: torch.Tensor, desired_goal: torch.Tensor, threshold: float = 0.05) -> torch.Tensor:
    """panda-gym's sparse reward, ``[..., 1]``: 0 where the goal is reached, −1 elsewhere."""
    return panda_goal_reached(achieved_goal, desired_goal, threshold).float() - 1.0


class SuccessReader(BaseInfoDictReader):
    """Writes ``info["is_success"]`` as a bool ``success`` entry of shape ``[1]``."""

    def __call__(self, info_dict: dict[str, Any], tensordict: TensorDictBase) -> TensorDictBase:
        value = bool(np.asarray(info_dict.get("is_success", False)))
        tensordict.set("success", torch.tensor([value], device=tensordict.device))
        return tensordict

    @property
    def info_spec(self):
        return {"success": Unbounded(shape=(1,), dtype=torch.bool)}


class SeededEpisodes(gym.Wrapper):
    """Makes every episode after a seeded reset reproducible.

    panda-gym 3.0.7's ``RobotTaskEnv.reset`` runs ``self.task.np_random, _ = seeding.np_random(seed)``
    on *every* reset, so a reset without a seed draws goals and object poses from OS entropy: only
    the first episode after ``set_seed`` was reproducible. Here a seeded reset starts a generator
    that hands each later reset its own seed; an env never seeded stays unseeded.
    """

    def __init__(self, env: gym.Env):
        super().__init__(env)
        self._episode_seeds: np.random.Generator | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            self._episode_seeds = np.random.default_rng(seed)
        elif self._episode_seeds is not None:
            seed = int(self._episode_seeds.integers(2**31))
        return self.env.reset(seed=seed, options=options)


def make_panda_env(task: str, *, seed: int | None = None, device: str = "cpu",
                   max_episode_steps: int | None = None, render_mode: str | None = None) -> TransformedEnv:
    """Build a panda-gym v3 task as a TorchRL env.

    Args:
        task: ``"PandaReach"``, ``"PandaPush"``, ``"PandaPickAndPlace"``, ``"PandaSlide"`` or
            ``"PandaStack"`` (``"-v3"`` suffix and short names such as ``"reach"`` accepted).
        seed: seeds the simulator when given.
        device: device of the produced tensors.
        max_episode_steps: horizon; panda-gym's own (50, Stack 100) when ``None``.
        render_mode: passed to ``gymnasium.make`` (``"rgb_array"`` for videos).

    The returned env has ``observation_layout`` and ``action_layout`` attributes (the named
    inputs and the physical action units the shipped controllers are written against) and
    ``goal_reward_fn`` / ``goal_success_fn`` (what hindsight relabelling recomputes).
    """
    import panda_gym  # noqa: F401  (registers the envs)

    name = canonical_task(task)
    kwargs = {} if render_mode is None else {"render_mode": render_mode}
    if max_episode_steps is not None:
        kwargs["max_episode_steps"] = max_episode_steps
    base = GymWrapper(SeededEpisodes(gym.make(f"{name}-v3", **kwargs)), device=device)
    base.set_info_dict_reader(SuccessReader())
    env = TransformedEnv(base, Compose(InitTracker(), StepCounter(), RewardSum()))
    if seed is not None:
        env.set_seed(seed)
    env.task_name = name
    env.observation_layout = PANDA_OBSERVATION_LAYOUTS[name]
    env.action_layout = PANDA_ACTION_LAYOUTS[name]
    threshold = PANDA_DISTANCE_THRESHOLDS[name]
    env.goal_reward_fn = functools.partial(panda_sparse_reward, threshold=threshold)
    env.goal_success_fn = functools.partial(panda_goal_reached, threshold=threshold)
    return env
