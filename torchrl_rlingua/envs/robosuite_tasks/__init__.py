"""RLBench-like manipulation tasks built as robosuite environments (Panda, objects from MJCF primitives).

The RLingua paper's RLBench benchmark needs CoppeliaSim; these tasks reproduce its interface with
robosuite 1.5 + MuJoCo (see :mod:`.base` for the action/observation definition and the fast control
path, and each task module's docstring for its scene and success condition).

Public API:

* :data:`RLBENCH_LIKE_TASKS`: the twelve task names, in the paper's order.
* :func:`make_rlbench_like_env` -> a TorchRL env (``GymWrapper``) with entries ``observation``
  (float32 flat vector), ``success`` (bool [1]), ``reward``, ``done``/``terminated``/``truncated``.
* :data:`RLBENCH_OBSERVATION_LAYOUTS` ``[task]``: named fields -> slices of ``"observation"``;
  :data:`RLBENCH_ACTION_LAYOUT`: the 7-D action (0.05 m, 0.15 rad, gripper).
* :func:`make_gym_env` / :data:`RLBENCH_GYM_ENVS` ``[task]``: plain gymnasium env classes
  (controller-only evaluation without TorchRL); :data:`RLBENCH_TASK_CLASSES` ``[task]``: the
  robosuite env classes.
"""
from __future__ import annotations

from importlib import import_module

from ...controllers.layout import ActionLayout, ObservationLayout
from .base import POSITION_STEP_M, ROTATION_STEP_RAD, RLBenchLikeTask
from .gym_env import RLBenchLikeGymEnv

RLBENCH_LIKE_TASKS = (
    "push_button",
    "meat_off_grill",
    "close_jar",
    "slide_block_to_target",
    "put_item_in_container",
    "take_lid_off_saucepan",
    "open_drawer",
    "close_drawer",
    "take_usb_out_of_computer",
    "unplug_charger",
    "take_umbrella_out_of_umbrella_stand",
    "phone_on_base",
)

#: task name -> (module, robosuite env class name); tasks not listed here are not implemented yet
_IMPLEMENTED = {
    "push_button": ("push_button", "PushButton"),
    "open_drawer": ("open_drawer", "OpenDrawer"),
    "close_drawer": ("close_drawer", "CloseDrawer"),
    "put_item_in_container": ("put_item_in_container", "PutItemInContainer"),
    "slide_block_to_target": ("slide_block_to_target", "SlideBlockToTarget"),
    "phone_on_base": ("phone_on_base", "PhoneOnBase"),
    "meat_off_grill": ("meat_off_grill", "MeatOffGrill"),
    "close_jar": ("close_jar", "CloseJar"),
    "take_lid_off_saucepan": ("take_lid_off_saucepan", "TakeLidOffSaucepan"),
    "take_usb_out_of_computer": ("take_usb_out_of_computer", "TakeUsbOutOfComputer"),
    "unplug_charger": ("unplug_charger", "UnplugCharger"),
    "take_umbrella_out_of_umbrella_stand": ("take_umbrella_out_of_umbrella_stand", "TakeUmbrellaOutOfUmbrellaStand"),
}

RLBENCH_TASK_CLASSES: dict[str, type] = {
    name: getattr(import_module(f"{__name__}.{mod}"), cls) for name, (mod, cls) in _IMPLEMENTED.items()
}


def _gym_class(task: str, task_cls: type) -> type:
    name = task_cls.__name__ + "GymEnv"
    return type(name, (RLBenchLikeGymEnv,), {"task_cls": task_cls, "__module__": __name__,
                                             "__doc__": f"gymnasium env of the ``{task}`` task.\n\n" + (import_module(task_cls.__module__).__doc__ or "")})


RLBENCH_GYM_ENVS: dict[str, type] = {task: _gym_class(task, cls) for task, cls in RLBENCH_TASK_CLASSES.items()}
globals().update({cls.__name__: cls for cls in RLBENCH_GYM_ENVS.values()})


def _layout(task_cls: type) -> ObservationLayout:
    fields, start = {}, 0
    for name, size in task_cls.field_sizes().items():
        fields[name] = ("observation", start, start + size)
        start += size
    return ObservationLayout(fields)


RLBENCH_OBSERVATION_LAYOUTS: dict[str, ObservationLayout] = {
    task: _layout(cls) for task, cls in RLBENCH_TASK_CLASSES.items()
}

RLBENCH_ACTION_LAYOUT = ActionLayout(
    [("gripper_displacement", 3, POSITION_STEP_M), ("gripper_rotation", 3, ROTATION_STEP_RAD), ("gripper_command", 1, 1.0)]
)


def _check_task(task: str) -> str:
    if task not in RLBENCH_LIKE_TASKS:
        raise ValueError(f"unknown task {task!r}; expected one of {RLBENCH_LIKE_TASKS}")
    if task not in RLBENCH_TASK_CLASSES:
        raise NotImplementedError(f"task {task!r} is not implemented yet; available: {tuple(RLBENCH_TASK_CLASSES)}")
    return task


def make_gym_env(task: str, *, seed=None, **kwargs) -> RLBenchLikeGymEnv:
    """The plain gymnasium env of ``task`` (kwargs: ``horizon``, ``control_period``, ...)."""
    return RLBENCH_GYM_ENVS[_check_task(task)](seed=seed, **kwargs)


def make_rlbench_like_env(task: str, *, seed=None, device="cpu", **kwargs):
    """A TorchRL env (``torchrl.envs.GymWrapper``) of ``task``.

    Entries: ``observation`` (float32 ``[obs_dim]``), ``success`` (bool ``[1]``), ``reward`` (``[1]``),
    ``done``/``terminated``/``truncated``, ``is_init``; action ``[7]`` bounded in ``[-1, 1]``. Like
    :func:`~torchrl_rlingua.envs.make_panda_env`'s, the env carries ``observation_layout`` and
    ``action_layout`` for the controllers.
    """
    import torch
    from torchrl.data import Binary
    from torchrl.envs import Compose, GymWrapper, InitTracker, RewardSum, StepCounter, TransformedEnv
    from torchrl.envs.gym_like import default_info_dict_reader

    gym_env = make_gym_env(task, seed=seed, **kwargs)
    base = GymWrapper(gym_env, device=device)
    base.set_info_dict_reader(
        default_info_dict_reader(["success"], spec=[Binary(n=1, shape=(1,), dtype=torch.bool, device=device)])
    )
    env = TransformedEnv(base, Compose(InitTracker(), StepCounter(), RewardSum()))
    if seed is not None:
        env.set_seed(seed)
    # The same attributes as make_panda_env's, so training and controllers treat both alike.
    env.task_name = task
    env.observation_layout = RLBENCH_OBSERVATION_LAYOUTS[task]
    env.action_layout = RLBENCH_ACTION_LAYOUT
    env.goal_reward_fn = env.goal_success_fn = None  # no goal entries: no hindsight relabelling
    return env


__all__ = [
    "RLBENCH_LIKE_TASKS",
    "RLBENCH_TASK_CLASSES",
    "RLBENCH_GYM_ENVS",
    "RLBENCH_OBSERVATION_LAYOUTS",
    "RLBENCH_ACTION_LAYOUT",
    "RLBenchLikeTask",
    "RLBenchLikeGymEnv",
    "make_gym_env",
    "make_rlbench_like_env",
] + [cls.__name__ for cls in RLBENCH_GYM_ENVS.values()]
