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
needs it recomputed, never copied: :class:`~torchrl_rlingua.data.GoalRelabel` does this with the
task's :class:`~torchrl_rlingua.tasks.GoalSpec`, the same distance test panda-gym applies.

Importing this module registers the five tasks (see :mod:`torchrl_rlingua.tasks`).
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import sys

import gymnasium as gym
import numpy as np
from torchrl.envs import TransformedEnv

from ..tasks import GoalSpec, TaskSpec, get_task, register_task
from .builder import build_env
from .panda_layouts import PANDA_ACTION_LAYOUTS, PANDA_OBSERVATION_LAYOUTS, PANDA_TASKS

#: panda-gym's ``distance_threshold`` of each v3 task (Stack's spans both objects' 6-D goal).
PANDA_DISTANCE_THRESHOLDS = {"PandaReach": 0.05, "PandaPush": 0.05, "PandaPickAndPlace": 0.05,
                             "PandaSlide": 0.05, "PandaStack": 0.1}
#: The controller module of each task (``torchrl_rlingua.controllers.panda.<module>``).
_CONTROLLER_MODULES = {"PandaReach": "reach", "PandaPush": "push", "PandaPickAndPlace": "pick_and_place",
                       "PandaSlide": "slide", "PandaStack": "stack"}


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


@contextlib.contextmanager
def quiet_c_output():
    """Silence what pybullet's C code prints on fds 1 and 2 (its build time, ``argv[0]=...`` lines)
    while panda-gym is imported and an env connects; Python exceptions still propagate."""
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = [os.dup(1), os.dup(2)]
        devnull = os.open(os.devnull, os.O_WRONLY)
    except (OSError, ValueError, AttributeError):  # no real fds (unusual embeddings)
        yield
        return
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        with contextlib.suppress(OSError, AttributeError):  # C stdio buffers what it printed: drop it here
            ctypes.CDLL(None).fflush(None)
        for fd, copy in ((1, saved[0]), (2, saved[1])):
            os.dup2(copy, fd)
            os.close(copy)
        os.close(devnull)


def make_panda_gym_env(task: str, *, seed: int | None = None, **kwargs) -> gym.Env:
    """The gymnasium env ``{task}-v3`` (``kwargs``: ``max_episode_steps``, ``render_mode``), seeded per episode.

    ``seed`` is not used here: the env gets it at its first reset (see :class:`SeededEpisodes`).
    """
    kwargs = {k: v for k, v in kwargs.items() if v is not None}
    with quiet_c_output():
        import panda_gym  # noqa: F401  (registers the envs; pybullet prints its build time on import)

        return SeededEpisodes(gym.make(f"{task}-v3", **kwargs))


def make_panda_env(task: str, *, seed: int | None = None, device: str = "cpu",
                   max_episode_steps: int | None = None, render_mode: str | None = None) -> TransformedEnv:
    """Build a panda-gym v3 task as a TorchRL env (:func:`~torchrl_rlingua.envs.make_task_env` for panda).

    Args:
        task: ``"PandaReach"``, ``"PandaPush"``, ``"PandaPickAndPlace"``, ``"PandaSlide"`` or
            ``"PandaStack"`` (``"-v3"`` suffix and short names such as ``"reach"`` accepted).
        seed: seeds the simulator when given.
        device: device of the produced tensors.
        max_episode_steps: horizon; panda-gym's own (50, Stack 100) when ``None``.
        render_mode: passed to ``gymnasium.make`` (``"rgb_array"`` for videos).
    """
    spec = get_task(task)
    if spec.family != "panda":
        raise ValueError(f"{task!r} is not a panda-gym task (family {spec.family!r})")
    return build_env(spec, seed=seed, device=device, max_episode_steps=max_episode_steps, render_mode=render_mode)


#: imperfect controller variants per task (torchrl_rlingua/controllers/panda/variants; issue 23 §1)
_CONTROLLER_VARIANTS = {
    "PandaReach": ("xy-swapped", "safety-floor"),
    "PandaPush": ("draft", "standoff-at-face", "short-standoff", "arctan-heading"),
    "PandaPickAndPlace": ("draft", "tight-held-width", "high-grasp"),
    "PandaSlide": ("draft", "soft-strike", "finger-width"),
    "PandaStack": ("draft", "strict-placed", "nominal-grip", "loose-grip"),
}


def _ident(variant: str) -> str:
    return variant.replace("-", "_").replace(".", "_")


def _register() -> None:
    import functools

    for name in PANDA_TASKS:
        register_task(TaskSpec(
            name=name,
            family="panda",
            make_gym_env=functools.partial(make_panda_gym_env, name),
            observation_layout=PANDA_OBSERVATION_LAYOUTS[name],
            action_layout=PANDA_ACTION_LAYOUTS[name],
            success_key="is_success",
            success_at="ever",
            terminates_on_success=True,
            goal=GoalSpec(threshold=PANDA_DISTANCE_THRESHOLDS[name]),
            controllers={"polished": f"torchrl_rlingua.controllers.panda.{_CONTROLLER_MODULES[name]}:controller",
                         **{v: f"torchrl_rlingua.controllers.panda.variants.{_CONTROLLER_MODULES[name]}_{_ident(v)}:controller"
                            for v in _CONTROLLER_VARIANTS[name]}},
            prompt_task=name,
            aliases=(name[len("Panda"):],),
            description=f"panda-gym {name}-v3",
        ))


_register()
