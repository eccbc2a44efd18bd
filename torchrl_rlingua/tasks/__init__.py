"""The task registry: :class:`TaskSpec` records and the functions that register and find them.

    from torchrl_rlingua.tasks import get_task, register_task, TaskSpec, GoalSpec
    spec = get_task("PandaPush")           # also "push", "PandaPush-v3"
    spec.observations.names                # the controller's named inputs

This is the bottom layer of the package: it imports nothing from ``envs``, ``controllers``,
``llm`` or the training code (built-in tasks are found by module name, see :mod:`.registry`).
"""
from .goals import GoalSpec, goal_reached, sparse_goal_reward
from .registry import UnknownTaskError, did_you_mean, get_task, register_task, task_names, unregister_task
from .spec import TaskSpec, resolve_ref

__all__ = ["GoalSpec", "TaskSpec", "UnknownTaskError", "did_you_mean", "get_task", "goal_reached", "register_task", "resolve_ref",
           "sparse_goal_reward", "task_names", "unregister_task"]
