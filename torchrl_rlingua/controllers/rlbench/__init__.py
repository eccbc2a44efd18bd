"""Rule-based controllers for the RLBench-like robosuite tasks, written in the RLingua code template.

Each ``controller(**named_inputs) -> np.ndarray`` takes the task's named observation fields
(:data:`torchrl_rlingua.envs.robosuite_tasks.RLBENCH_OBSERVATION_LAYOUTS`, 1-D numpy arrays for one
env) and returns a 7-D *physical* action (metres, radians, gripper +1 open / -1 close); convert it with
:data:`torchrl_rlingua.envs.robosuite_tasks.RLBENCH_ACTION_LAYOUT` ``.to_normalized``.

``RLBENCH_CONTROLLERS`` (``{task: controller}``) loads on first use, so that importing
:mod:`.primitives` (as the sandbox worker does) stays numpy-only.
"""
from importlib import import_module


def __getattr__(name):
    if name != "RLBENCH_CONTROLLERS":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    from ...envs.robosuite_tasks.registration import RLBENCH_LIKE_TASKS

    controllers = {task: import_module(f"{__name__}.{task}").controller for task in RLBENCH_LIKE_TASKS}
    globals()["RLBENCH_CONTROLLERS"] = controllers
    return controllers
