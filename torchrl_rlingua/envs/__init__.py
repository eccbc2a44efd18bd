"""Environments: every registered task as a TorchRL env (:func:`make_task_env`).

Built-in families: panda-gym v3 (:mod:`.panda`), the RLBench-like robosuite tasks
(:mod:`.robosuite_tasks`) and gymnasium-robotics Fetch (:mod:`.fetch`). Each declares its tasks in
the task registry (:mod:`torchrl_rlingua.tasks`), which is what :func:`make_task_env` reads.
"""
from ..tasks import goal_reached, sparse_goal_reward
from .builder import SuccessReader, build_env, make_task_env
from .fetch import FETCH_ACTION_LAYOUT, FETCH_OBSERVATION_LAYOUTS, FETCH_TASKS, make_fetch_gym_env
from .panda import PANDA_DISTANCE_THRESHOLDS, make_panda_env
from .panda_layouts import PANDA_ACTION_LAYOUTS, PANDA_OBSERVATION_LAYOUTS, PANDA_TASKS


def __getattr__(name: str):
    if name in ("RLBENCH_LIKE_TASKS", "RLBENCH_ACTION_LAYOUT", "RLBENCH_OBSERVATION_LAYOUTS", "make_rlbench_like_env"):
        from . import robosuite_tasks

        return getattr(robosuite_tasks, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["FETCH_ACTION_LAYOUT", "FETCH_OBSERVATION_LAYOUTS", "FETCH_TASKS", "PANDA_ACTION_LAYOUTS",
           "PANDA_DISTANCE_THRESHOLDS", "PANDA_OBSERVATION_LAYOUTS", "PANDA_TASKS", "RLBENCH_ACTION_LAYOUT",
           "RLBENCH_LIKE_TASKS", "RLBENCH_OBSERVATION_LAYOUTS", "SuccessReader", "build_env", "goal_reached",
           "make_fetch_gym_env", "make_panda_env", "make_rlbench_like_env", "make_task_env", "sparse_goal_reward"]
