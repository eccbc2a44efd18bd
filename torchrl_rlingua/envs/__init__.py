"""Environments: panda-gym v3 tasks and (see ``robosuite_tasks``) RLBench-like robosuite tasks."""
from __future__ import annotations

from typing import Callable

from .panda import (PANDA_DISTANCE_THRESHOLDS, make_panda_env, panda_goal_reached, panda_sparse_reward)
from .panda_layouts import PANDA_ACTION_LAYOUTS, PANDA_OBSERVATION_LAYOUTS, PANDA_TASKS, canonical_task


def _is_panda(task: str) -> bool:
    try:
        canonical_task(task)
        return True
    except ValueError:
        return False


def make_task_env(task: str, *, seed: int | None = None, **kwargs):
    """A panda-gym task (``"PandaReach"``, ...) or an RLBench-like robosuite task (``"push_button"``, ...)."""
    if _is_panda(task):
        return make_panda_env(task, seed=seed, **kwargs)
    from .robosuite_tasks import RLBENCH_LIKE_TASKS, make_rlbench_like_env

    if task not in RLBENCH_LIKE_TASKS:
        raise ValueError(f"unknown task {task!r}: expected one of {PANDA_TASKS} or {RLBENCH_LIKE_TASKS}")
    return make_rlbench_like_env(task, seed=seed, **kwargs)


def load_task_controller(task: str, path: str | None = None) -> Callable:
    """The controller to start from: the file at ``path`` (sandboxed), else the task's shipped one."""
    if path is not None:
        from ..llm import load_controller_file

        return load_controller_file(path)
    if _is_panda(task):
        from ..controllers.panda import PANDA_CONTROLLERS

        return PANDA_CONTROLLERS[canonical_task(task)]
    from ..controllers.rlbench import RLBENCH_CONTROLLERS

    return RLBENCH_CONTROLLERS[task]


_ROBOSUITE_EXPORTS = ("RLBENCH_LIKE_TASKS", "RLBENCH_OBSERVATION_LAYOUTS", "RLBENCH_ACTION_LAYOUT", "make_rlbench_like_env")


def __getattr__(name: str):
    # robosuite is imported only when its tasks are asked for (it is slow to import).
    if name in _ROBOSUITE_EXPORTS:
        from . import robosuite_tasks

        return getattr(robosuite_tasks, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [*_ROBOSUITE_EXPORTS,
    "PANDA_ACTION_LAYOUTS", "PANDA_DISTANCE_THRESHOLDS", "PANDA_OBSERVATION_LAYOUTS", "PANDA_TASKS",
    "load_task_controller", "make_panda_env", "make_task_env", "panda_goal_reached", "panda_sparse_reward",
]
